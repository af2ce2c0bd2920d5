"""The control socket is the user's alone and cannot be worn down: only a stale socket of ours is
removed, the default lives in a private directory found from the user id alone, the socket is
never open to others, idle clients time out, connections are capped, and the size limit is
said (issue 15, items 13-15)."""

from __future__ import annotations

import json
import os
import socket
import stat
import threading
import time

import pytest

from pfea_cli.config import DaemonSettings
from pfea_cli.daemon import control


def serve(path):
    return control.ControlServer(path, lambda msg: {"pong": msg["cmd"]})


def test_a_regular_file_at_the_socket_path_is_refused_and_kept(tmp_path) -> None:
    path = tmp_path / "pfea.sock"
    path.write_text("my notes")
    with pytest.raises(control.ControlError, match="not a socket"):
        serve(path)
    assert path.read_text() == "my notes"


def test_a_directory_at_the_socket_path_is_one_clear_error(tmp_path) -> None:
    path = tmp_path / "pfea.sock"
    path.mkdir()
    with pytest.raises(control.ControlError, match="not a socket"):
        serve(path)
    assert path.is_dir()


def test_a_stale_socket_of_ours_is_replaced(tmp_path) -> None:
    path = tmp_path / "pfea.sock"
    dead = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    dead.bind(str(path))
    dead.close()  # a socket file nobody listens on: what a crash leaves
    server = serve(path)
    try:
        assert control.request(path, {"cmd": "status"})["pong"] == "status"
    finally:
        server.close()


def test_the_socket_is_never_open_to_others(tmp_path) -> None:
    old = os.umask(0o000)  # even a careless umask in the shell
    try:
        server = serve(tmp_path / "pfea.sock")
    finally:
        os.umask(old)
    try:
        mode = stat.S_IMODE(os.lstat(tmp_path / "pfea.sock").st_mode)
        assert mode & 0o077 == 0, oct(mode)
    finally:
        server.close()


def test_the_default_path_is_private_and_the_same_from_any_shell(monkeypatch, tmp_path) -> None:
    monkeypatch.setenv("XDG_RUNTIME_DIR", str(tmp_path))
    first = control.socket_path(DaemonSettings())
    monkeypatch.setenv("XDG_RUNTIME_DIR", "/nonexistent")
    monkeypatch.delenv("TMPDIR", raising=False)
    assert control.socket_path(DaemonSettings()) == first
    st = os.lstat(first.parent)
    assert stat.S_ISDIR(st.st_mode) and st.st_uid == os.getuid()
    assert stat.S_IMODE(st.st_mode) == 0o700


def test_a_directory_open_to_others_is_refused(tmp_path) -> None:
    d = tmp_path / "shared"
    d.mkdir()
    d.chmod(0o777)
    with pytest.raises(control.ControlError, match="open to others"):
        control.check_private(d)
    link = tmp_path / "link"
    link.symlink_to(tmp_path)
    with pytest.raises(control.ControlError, match="not a directory"):
        control.check_private(link)


def test_idle_clients_time_out_and_connections_are_capped(monkeypatch, tmp_path) -> None:
    monkeypatch.setattr(control._Handler, "timeout", 0.5)
    path = tmp_path / "pfea.sock"
    server = serve(path)
    idle = []
    try:
        before = threading.active_count()
        for _ in range(100):
            s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
            s.connect(str(path))
            idle.append(s)
        time.sleep(0.2)
        assert threading.active_count() - before <= control.MAX_CONNECTIONS + 2
        refused = idle[-1].recv(200)
        assert b"too many connections" in refused
        idle[0].settimeout(3.0)
        assert idle[0].recv(10) == b""  # the server hung up on the idle client
        deadline = time.monotonic() + 5.0
        while True:  # the slots come back: the daemon serves again
            try:
                assert control.request(path, {"cmd": "status"})["pong"] == "status"
                break
            except control.ControlError:
                assert time.monotonic() < deadline, "the server never recovered"
                time.sleep(0.1)
    finally:
        for s in idle:
            s.close()
        server.close()


def test_the_size_limit_is_said(tmp_path) -> None:
    path = tmp_path / "pfea.sock"
    server = serve(path)
    try:
        with pytest.raises(control.ControlError, match=r"at most 65,536"):
            control.request(path, {"cmd": "send", "text": "x" * 100_000})
        with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as s:
            s.connect(str(path))
            s.sendall(json.dumps({"cmd": "send", "text": "y" * 100_000}).encode() + b"\n")
            reply = json.loads(s.makefile("rb").readline())
        assert reply["ok"] is False and "over 65,536 bytes" in reply["error"]
        assert control.request(path, {"cmd": "status"})["pong"] == "status"
    finally:
        server.close()

"""JAKA protocol over loopback: request/reply against a scripted peer (stale and split replies,
error replies, timeouts, closed and refused connections)."""

from __future__ import annotations

import socket
import threading

import pytest

from pfea_cli.robots.arm import ArmError
from pfea_cli.robots.jaka_protocol import (
    JakaCommandError,
    JakaConnection,
    JakaConnectionError,
    JakaTimeoutError,
    JsonStream,
)

# --- request / reply against a scripted loopback peer ------------------------------------


class Peer:
    """Accepts one client, records requests, answers with scripted raw writes."""

    def __init__(self, script) -> None:
        self.listener = socket.socket()
        self.listener.bind(("127.0.0.1", 0))
        self.listener.listen(1)
        self.port = self.listener.getsockname()[1]
        self.requests: list[dict] = []
        self.script = script
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self) -> None:
        conn, _ = self.listener.accept()
        stream = JsonStream()
        with conn:
            for action in self.script:
                while True:
                    got = stream.feed(conn.recv(4096))
                    if got:
                        self.requests += got
                        break
                if action is None:
                    return
                for chunk in action:
                    conn.sendall(chunk)
            conn.recv(1)

    def client(self, timeout_s: float = 1.0) -> JakaConnection:
        c = JakaConnection("127.0.0.1", self.port, timeout_s, 1.0)
        c.open()
        return c


def test_request_sends_cmdname_and_fields_and_returns_the_reply() -> None:
    peer = Peer([[b'{"cmdName":"moveL","errorCode":"0","errorMsg":""}']])
    c = peer.client()
    reply = c.request("moveL", relFlag=0, cartPosition=[1, 2, 3, 180, 0, 0], speed=50.0)
    assert reply["errorCode"] == "0"
    peer.thread.join(2)
    assert peer.requests == [
        {"cmdName": "moveL", "relFlag": 0, "cartPosition": [1, 2, 3, 180, 0, 0], "speed": 50.0}
    ]


def test_stale_replies_are_skipped_and_split_reply_is_reassembled() -> None:
    stale = b'{"cmdName":"get_data","errorCode":"0","inpos":false}'
    reply = b'{"cmdName":"get_tcp_pos","errorCode":"0","tcp_pos":[1,2,3,180,0,0]}'
    peer = Peer([[stale + reply[:10], reply[10:30], reply[30:]]])
    assert peer.client().request("get_tcp_pos")["tcp_pos"] == [1, 2, 3, 180, 0, 0]


def test_error_reply_raises_with_code_and_message() -> None:
    peer = Peer([[b'{"cmdName":"moveL","errorCode":"2","errorMsg":"call moveL failed"}']])
    with pytest.raises(JakaCommandError, match="errorCode 2: call moveL failed") as info:
        peer.client().request("moveL")
    assert info.value.code == "2"
    assert isinstance(info.value, ArmError)


def test_timeout_and_closed_connection() -> None:
    peer = Peer([[]])
    c = peer.client(timeout_s=0.2)
    with pytest.raises(JakaTimeoutError, match="within 0.2 s"):
        c.request("get_data")
    assert not c.is_open
    peer = Peer([None])
    c = peer.client()
    with pytest.raises(JakaConnectionError, match="closed the connection"):
        c.request("get_data")
    with pytest.raises(JakaConnectionError, match="call connect"):
        c.request("get_data")


def test_connect_refused_names_the_setting() -> None:
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    with pytest.raises(JakaConnectionError, match=r"\[jaka\] host/command_port"):
        JakaConnection("127.0.0.1", port, 0.5, 0.5).open()

"""`pfea doctor`'s arm checks against the loopback JAKA emulator: ports that answer, power and
enable state, a protective stop latched by the emulator's fault injection, an emergency stop,
and a controller that is not there. The doctor only reads: it must never power on, enable,
clear or move the arm."""

from __future__ import annotations

import socket
import time

from pfea_cli.config import Config, replace
from pfea_cli.doctor import arm
from pfea_cli.doctor.report import Context
from pfea_cli.emulator.jaka_emulator import Fault, JakaEmulator
from pfea_cli.robots.jaka_protocol import JakaConnection

READ_ONLY = {"get_robot_state", "get_data"}


def _cfg(emu: JakaEmulator | None = None, port: int = 1, state_port: int = 2) -> Config:
    cfg = replace(Config(), "arm", kind="jaka")
    if emu is not None:
        port = emu.command_port
        state_port = emu.state_port if emu.state_port > 0 else _closed_port()
    return replace(cfg, "jaka", host="127.0.0.1", command_port=port, state_port=state_port)


def _closed_port() -> int:
    with socket.socket() as s:  # bound, never listened on, closed: nobody answers there
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _by_name(checks):
    return {c.name: c for c in checks}


def _bring_up(emu: JakaEmulator) -> JakaConnection:
    conn = JakaConnection("127.0.0.1", emu.command_port, 2.0, 2.0)
    conn.open()
    conn.request("power_on")
    conn.request("enable_robot")
    return conn


def test_a_ready_controller_answers_on_both_ports() -> None:
    with JakaEmulator(command_port=0, state_port=0, state_period_s=0.05) as emu:
        _bring_up(emu).close()
        before = len(emu.requests)
        c = _by_name(arm.checks(Context(_cfg(emu))))
        sent = {r["cmdName"] for r in list(emu.requests)[before:]}
    assert sent == READ_ONLY
    assert [x.status for x in c.values()] == ["ok", "ok", "ok"], c
    assert f"127.0.0.1:{emu.command_port} answers" in c["command port"].found
    assert "streams state" in c["state port"].found
    state = c["robot state"]
    assert "powered on, enabled, no stop latched; tool at (0.300, 0.000, 0.450) m" in state.found


def test_a_powered_off_arm_is_a_warning_and_the_doctor_leaves_it_off() -> None:
    with JakaEmulator(command_port=0, state_port=-1) as emu:
        c = _by_name(arm.checks(Context(_cfg(emu))))
        assert not emu.arm.powered and not emu.arm.enabled
        sent = {r["cmdName"] for r in emu.requests}
    assert sent == READ_ONLY
    assert c["robot state"].status == "warn"
    assert "powered off, disabled" in c["robot state"].found
    assert "pfea powers it on and enables it when it connects" in c["robot state"].found
    assert c["state port"].status == "warn"  # pfea reads state on the command port: not a ✗


def test_a_protective_stop_is_a_cross_with_its_fix() -> None:
    with JakaEmulator(command_port=0, state_port=0, speed_scale=10.0) as emu:
        conn = _bring_up(emu)
        emu.inject(Fault("protective_stop", seconds=0.05))
        conn.request("moveL", relFlag=1, cartPosition=[50, 0, 0, 0, 0, 0], speed=100, accel=500)
        time.sleep(0.3)
        conn.close()
        before = len(emu.requests)
        c = _by_name(arm.checks(Context(_cfg(emu))))
        sent = {r["cmdName"] for r in list(emu.requests)[before:]}
        assert emu.arm.protective_stop  # still latched: the doctor cleared nothing
    assert sent == READ_ONLY
    state = c["robot state"]
    assert state.status == "fail" and "protective stop latched" in state.found
    assert "clear_protective_stop_on_connect" in state.fix
    assert state.data["protective_stop"] is True


def test_an_emergency_stop_is_a_cross() -> None:
    with JakaEmulator(command_port=0, state_port=0) as emu:
        _bring_up(emu).close()
        with emu.arm.lock:
            emu.arm.emergency_stop = True  # the emulator has no command for the red button
        c = _by_name(arm.checks(Context(_cfg(emu))))
    assert c["robot state"].status == "fail"
    assert c["robot state"].fix == "release the emergency stop on the pendant / cabinet"


def test_no_controller_is_a_cross_naming_the_keys_and_the_emulator() -> None:
    port = _closed_port()
    c = _by_name(arm.checks(Context(_cfg(port=port, state_port=port))))
    assert c["command port"].status == "fail" and f"127.0.0.1:{port}" in c["command port"].found
    assert "[jaka] host / command_port" in c["command port"].fix
    assert "pfea jaka-emulator" in c["command port"].fix
    assert "robot state" not in c


def test_the_sim_arm_checks_the_simulator_and_leaves_jaka_alone() -> None:
    c = _by_name(arm.checks(Context(Config())))
    assert c["simulator"].status == "ok" and "UR5e + Robotiq 2F-85" in c["simulator"].found
    assert c["jaka"].status == "skip"
    asked = Context(Config(), explicit=frozenset({"arm"}))  # the default host is nobody's arm
    assert [x.name for x in arm.checks(asked)] == ["simulator", "jaka"]
    assert [x.name for x in arm.checks(Context(Config(), quick=True))] == ["simulator"]

"""Arm: the simulator's pieces for `[arm] kind = "sim"`; for "jaka", the controller's command port
(10001) and state port (10000), its power / enable state and any latched stop.

Read-only: only get_robot_state and get_data are sent (no power_on, no enable, no clear_error,
no motion); the socket is closed without `quit` or `disable_robot`.
"""

from __future__ import annotations

import importlib.metadata
import importlib.util
import socket
import time
from pathlib import Path
from typing import Any

from pfea_cli.config import Config, JakaSettings
from pfea_cli.doctor.report import Check, Context, fail, ok, skip, warn
from pfea_cli.robots.jaka_protocol import (
    JakaConnection,
    JakaError,
    JakaProtocolError,
    JsonStream,
    cart_to_pose,
)

AREA = "arm"
KINDS = ("sim", "jaka")
CONNECT_TIMEOUT_S = 3.0
"""Longest wait for a TCP connection (or [jaka] connect_timeout_s when shorter), seconds."""
STATE_WAIT_S = 2.0
"""Seconds to wait for the first message on the state port."""
EMULATOR_HINT = (
    'no arm at hand: `pfea jaka-emulator` serves one on 127.0.0.1 (set [jaka] host = "127.0.0.1")'
)


def checks(ctx: Context) -> list[Check]:
    kind = ctx.cfg.arm.kind
    if kind not in KINDS:
        return [
            fail(AREA, "kind", f"unknown [arm] kind {kind!r}", 'set [arm] kind = "sim" or "jaka"')
        ]
    if kind == "jaka":
        return [] if ctx.quick else controller(ctx.cfg, needed=True)
    # The simulator is the arm here: [jaka] host is not probed even with --only arm (its
    # default address is nobody's controller).
    out = [simulator()]
    if not ctx.quick:
        out.append(
            skip(
                AREA,
                "jaka",
                'not used: [arm] kind = "sim"',
                'set [arm] kind = "jaka" and [jaka] host to check a JAKA controller',
            )
        )
    return out


def simulator() -> Check:
    """PyBullet and the UR5e + 2F-85 URDFs from airo-models (found, not loaded)."""
    name = "simulator"
    for pkg, dist in (("pybullet", "pybullet"), ("airo_models", "airo-models")):
        if importlib.util.find_spec(pkg) is None:
            return fail(AREA, name, f"{dist} is not installed", "pip install -e .")
    from airo_models import get_urdf_path

    urdfs = []
    for model in ("ur5e", "robotiq_2f_85"):
        try:
            path = Path(get_urdf_path(model))
        except Exception as exc:  # airo-models raises plain exceptions for unknown models
            return fail(AREA, name, f"airo-models has no {model} ({exc})", "pip install -e .")
        if not path.is_file():
            return fail(
                AREA, name, f"{path} is missing", "pip install --force-reinstall airo-models"
            )
        urdfs.append(str(path))
    pb = importlib.metadata.version("pybullet")
    return ok(
        AREA, name, f"PyBullet {pb}; UR5e + Robotiq 2F-85 URDFs from airo-models", urdfs=urdfs
    )


def controller(cfg: Config, needed: bool) -> list[Check]:
    j = cfg.jaka
    conn = JakaConnection(
        j.host, j.command_port, min(j.timeout_s, 5.0), min(j.connect_timeout_s, CONNECT_TIMEOUT_S)
    )
    t0 = time.perf_counter()
    try:
        conn.open()
        state = conn.request("get_robot_state")
        took = time.perf_counter() - t0
        data = conn.request("get_data")
    except JakaError as exc:
        conn.close()
        return [
            fail(
                AREA,
                "command port",
                f"{conn.address}: {str(exc).split(';')[0]}",
                "check the cable, the cabinet's IP and [jaka] host / command_port; "
                + EMULATOR_HINT,
                needed,
            ),
            _state_port(j, needed),
        ]
    conn.close()
    return [
        ok(
            AREA,
            "command port",
            f"{conn.address} answers (connect + get_robot_state in {took * 1000:.0f} ms)",
            needed,
            latency_s=round(took, 4),
        ),
        _state_port(j, needed),
        robot_state(cfg, state, data, needed),
    ]


def _state_port(j: JakaSettings, needed: bool) -> Check:
    """pfea reads state through get_data on the command port; the stream is for other tools,
    so silence here is a '!', not a ✗."""
    name = "state port"
    where = f"{j.host}:{j.state_port}"
    stream = JsonStream()
    try:
        with socket.create_connection(
            (j.host, j.state_port), timeout=min(j.connect_timeout_s, CONNECT_TIMEOUT_S)
        ) as sock:
            sock.settimeout(STATE_WAIT_S)
            deadline = time.monotonic() + STATE_WAIT_S
            while time.monotonic() < deadline:
                block = sock.recv(65536)
                if not block:
                    break
                got = stream.feed(block)
                if got:
                    keys = len(got[0])
                    return ok(AREA, name, f"{where} streams state ({keys} fields)", needed)
    except (OSError, JakaProtocolError) as exc:
        why = getattr(exc, "strerror", None) or str(exc) or type(exc).__name__
        return warn(
            AREA,
            name,
            f"{where}: {why} (pfea itself reads state on the command port)",
            "check [jaka] state_port",
            needed,
        )
    return warn(AREA, name, f"{where} sent no state within {STATE_WAIT_S:g} s", "", needed)


def _on(value: Any, on: str) -> bool:
    """get_robot_state answers strings ('powered_on', 'robot_enabled'); some firmware 0/1."""
    return value == on if isinstance(value, str) else bool(value)


def robot_state(cfg: Config, state: dict[str, Any], data: dict[str, Any], needed: bool) -> Check:
    """Power, enable and the stops, from get_robot_state and get_data."""
    name = "robot state"
    powered = _on(state.get("power"), "powered_on")
    enabled = _on(state.get("enable"), "robot_enabled")
    where = ""
    if isinstance(data.get("actual_position"), list):
        try:
            p = cart_to_pose(data["actual_position"], cfg.jaka.tool_yaw_offset_deg)
            where = f"; tool at ({p.x:.3f}, {p.y:.3f}, {p.z:.3f}) m"
        except (JakaProtocolError, TypeError, ValueError):
            where = ""
    power = f"{'powered on' if powered else 'powered off'}, {'enabled' if enabled else 'disabled'}"
    info = {"powered": powered, "enabled": enabled}
    info |= {"protective_stop": bool(data.get("protective_stop"))}
    info |= {"emergency_stop": bool(data.get("emergency_stop"))}
    if info["emergency_stop"]:
        return fail(
            AREA,
            name,
            f"the emergency stop is pressed ({power}{where})",
            "release the emergency stop on the pendant / cabinet",
            needed,
            **info,
        )
    if info["protective_stop"]:
        auto = cfg.jaka.clear_protective_stop_on_connect
        then = (
            "pfea clears it when it connects ([jaka] clear_protective_stop_on_connect = true)"
            if auto
            else "clear it on the pendant (or set [jaka] clear_protective_stop_on_connect = true)"
        )
        return fail(
            AREA,
            name,
            f"protective stop latched: the arm hit something or a limit ({power}{where})",
            f"find and remove what stopped it, then {then}",
            needed,
            **info,
        )
    if powered and enabled:
        return ok(AREA, name, f"{power}, no stop latched{where}", needed, **info)
    return warn(
        AREA,
        name,
        f"{power}, no stop latched{where}: pfea powers it on and enables it when it connects",
        "",
        needed,
        **info,
    )

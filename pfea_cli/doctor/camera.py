"""Camera: the RealSense a real arm reads (serial, USB, whether it offers the colour and depth
modes `[camera]` asks for) and the hand-eye calibration file `[camera] extrinsics_file` names
(readable, a rigid cam_to_world, its consistency error, the workspace in view)."""

from __future__ import annotations

import importlib
import importlib.metadata
import importlib.util
import json
from pathlib import Path
from typing import Any

import numpy as np

from pfea_cli.config import Config
from pfea_cli.doctor.report import Check, Context, fail, ok, skip, warn
from pfea_cli.perception.realsense import FPS

AREA = "camera"
CONSISTENCY_MM = 5.0
"""A calibration whose poses disagree by more than this (translation RMS, mm) is imprecise; the
same tolerance `pfea calibrate --sim` holds its result to."""
CONSISTENCY_DEG = 1.0
"""... or by more than this (rotation RMS, degrees)."""
RIGID_TOLERANCE = 1e-3
RECALIBRATE = "re-run `pfea calibrate` (it writes extrinsics.json)"


def checks(ctx: Context) -> list[Check]:
    real = ctx.cfg.arm.kind == "jaka"
    return [realsense(ctx, needed=real), calibration(ctx.cfg, real)]


# --- RealSense ------------------------------------------------------------------------------


def realsense(ctx: Context, needed: bool) -> Check:
    name = "realsense"
    installed = importlib.util.find_spec("pyrealsense2") is not None
    if not ctx.wants(AREA, needed) and not installed:
        return skip(
            AREA,
            name,
            'not used: [arm] kind = "sim" (pyrealsense2 is not installed)',
            "pip install pyrealsense2",
        )
    if not installed:
        return fail(
            AREA,
            name,
            "pyrealsense2 is not installed",
            "pip install pyrealsense2 (or give `pfea run --arm jaka` a --frames DIR)",
            needed,
        )
    version = _version()
    if ctx.quick:
        return ok(AREA, name, f"pyrealsense2 {version} installed", needed)
    rs = importlib.import_module("pyrealsense2")
    devices = list(rs.context().query_devices())
    if not devices:
        return fail(
            AREA,
            name,
            f"pyrealsense2 {version} sees no RealSense camera",
            "plug the D435i into a USB 3 port (`rs-enumerate-devices` should list it)",
            needed,
        )
    return _device(rs, devices[0], ctx.cfg, needed, len(devices))


def _version() -> str:
    try:
        return importlib.metadata.version("pyrealsense2")
    except importlib.metadata.PackageNotFoundError:
        return "?"


def _info(rs: Any, dev: Any, key: str) -> str:
    field = getattr(rs.camera_info, key)
    return str(dev.get_info(field)) if dev.supports(field) else "?"


def stream_modes(rs: Any, dev: Any) -> set[tuple[str, str, int, int, int]]:
    """(stream, format, width, height, fps) of every video profile the device offers."""
    modes = set()
    for sensor in dev.query_sensors():
        for profile in sensor.get_stream_profiles():
            if not profile.is_video_stream_profile():
                continue
            v = profile.as_video_stream_profile()
            kind = str(profile.stream_type()).split(".")[-1]
            fmt = str(profile.format()).split(".")[-1]
            modes.add((kind, fmt, int(v.width()), int(v.height()), int(profile.fps())))
    return modes


def _device(rs: Any, dev: Any, cfg: Config, needed: bool, count: int) -> Check:
    name = "realsense"
    w, h = cfg.camera.width, cfg.camera.height
    label = f"{_info(rs, dev, 'name')} serial {_info(rs, dev, 'serial_number')}"
    usb = _info(rs, dev, "usb_type_descriptor")
    label += f" (USB {usb})" + (f", 1 of {count}" if count > 1 else "")
    modes = stream_modes(rs, dev)
    wanted = [("color", "rgb8", w, h, FPS), ("depth", "z16", w, h, FPS)]
    missing = [m for m in wanted if m not in modes]
    data = {"usb": usb, "modes": sorted(f"{k} {f} {x}x{y}@{r}" for k, f, x, y, r in modes)}
    if missing:
        sizes = sorted({(x, y) for k, f, x, y, r in modes if k == "color" and r == FPS})
        offered = ", ".join(f"{x}x{y}" for x, y in sizes) or "none"
        return fail(
            AREA,
            name,
            f"{label} offers no {' / '.join(f'{k} {f}' for k, f, *_ in missing)} at "
            f"{w}x{h}@{FPS} (colour sizes at {FPS} fps: {offered})",
            "set [camera] width / height to a size it offers",
            needed,
            **data,
        )
    found = f"{label}: colour rgb8 and depth z16 at {w}x{h}@{FPS}"
    if usb.startswith("2"):
        return warn(AREA, name, f"{found}, but on USB 2", "use a USB 3 port and cable", needed)
    return ok(AREA, name, found, needed, **data)


# --- calibration ----------------------------------------------------------------------------


def calibration(cfg: Config, real: bool) -> Check:
    name = "calibration"
    path = cfg.camera.extrinsics_file
    if not path:
        if real:
            return fail(
                AREA,
                name,
                "no [camera] extrinsics_file: the real arm needs the camera's pose",
                'run `pfea calibrate`, then set [camera] extrinsics_file = "extrinsics.json"',
            )
        return skip(AREA, name, "not used: the simulated camera's pose is [camera] eye / target")
    p = Path(path).expanduser()
    try:
        T, data = read_calibration(p)
    except ValueError as exc:
        return fail(AREA, name, str(exc), RECALIBRATE + ", or clear [camera] extrinsics_file")
    problem = rigid_problem(T)
    if problem:
        return fail(
            AREA, name, f"{p}: cam_to_world is not a rigid transform ({problem})", RECALIBRATE
        )
    return _consistency(cfg, p, T, data)


def read_calibration(p: Path) -> tuple[np.ndarray, dict[str, Any]]:
    """cam_to_world and the whole file; ValueError naming what is wrong."""
    if not p.is_file():
        raise ValueError(f"calibration file {p} not found")
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
    except (ValueError, UnicodeDecodeError) as exc:
        raise ValueError(f"{p} is not JSON ({exc})") from None
    if not isinstance(data, dict):
        raise ValueError(f"{p} holds no JSON object")
    if data.get("mode") == "eye_in_hand" or "cam_to_world" not in data:
        raise ValueError(
            f"{p} holds no fixed-camera (eye-to-hand) cam_to_world"
            + (" (it is an eye-in-hand calibration)" if data.get("mode") == "eye_in_hand" else "")
        )
    try:
        T = np.array(data["cam_to_world"], dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{p}: cam_to_world is not a matrix of numbers") from None
    if T.shape != (4, 4) or not np.all(np.isfinite(T)):
        raise ValueError(f"{p}: cam_to_world must be 4 x 4 finite numbers, got shape {T.shape}")
    return T, data


def rigid_problem(T: np.ndarray) -> str:
    """Why T is not a rotation + translation; empty when it is one."""
    R = T[:3, :3]
    off = float(np.max(np.abs(R.T @ R - np.eye(3))))
    if off > RIGID_TOLERANCE:
        return f"its rotation is not orthonormal, off by {off:.3g}"
    if np.linalg.det(R) < 0:
        return "its rotation is a reflection (determinant -1)"
    if not np.allclose(T[3], [0.0, 0.0, 0.0, 1.0], atol=RIGID_TOLERANCE):
        return f"its last row is {T[3].round(4).tolist()}, not [0, 0, 0, 1]"
    return ""


def _consistency(cfg: Config, p: Path, T: np.ndarray, data: dict[str, Any]) -> Check:
    name = "calibration"
    eye = T[:3, 3]
    found = f"{p}: camera at ({eye[0]:.3f}, {eye[1]:.3f}, {eye[2]:.3f}) m"
    figures: dict[str, Any] = {"camera_m": eye.round(4).tolist()}
    err_mm, err_deg = data.get("translation_error_mm"), data.get("rotation_error_deg")
    if isinstance(err_mm, (int, float)) and isinstance(err_deg, (int, float)):
        figures |= {"translation_error_mm": err_mm, "rotation_error_deg": err_deg}
        found += f", consistency {err_mm:.2f} mm / {err_deg:.3f} deg"
        poses = data.get("poses")
        found += f" over {poses} poses" if isinstance(poses, int) else ""
        if err_mm > CONSISTENCY_MM or err_deg > CONSISTENCY_DEG:
            return warn(
                AREA,
                name,
                f"{found}: above {CONSISTENCY_MM:g} mm / {CONSISTENCY_DEG:g} deg, grasps will "
                "land off target",
                "re-run `pfea calibrate --poses 24` with the board well lit and in full view",
                **figures,
            )
    else:
        found += " (the file holds no consistency figures)"
    view = _workspace_in_view(cfg, T)
    if view:
        return warn(AREA, name, f"{found}; {view}", "re-run `pfea calibrate`", **figures)
    return ok(AREA, name, found + "; the workspace centre is in view", **figures)


def _workspace_in_view(cfg: Config, T: np.ndarray) -> str:
    """Why the workspace centre (on the table) is not in the image; empty when it is."""
    lo, hi = np.array(cfg.arm.workspace_min), np.array(cfg.arm.workspace_max)
    centre = np.array([(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, lo[2], 1.0])
    c = np.linalg.inv(T) @ centre
    if c[2] <= 0:
        return "the workspace centre is behind the camera"
    cam = cfg.camera
    u, v = cam.fx * c[0] / c[2] + cam.cx, cam.fy * c[1] / c[2] + cam.cy
    if not (0 <= u < cam.width and 0 <= v < cam.height):
        return (
            f"the workspace centre falls outside the {cam.width}x{cam.height} image "
            f"(pixel {u:.0f}, {v:.0f})"
        )
    return ""

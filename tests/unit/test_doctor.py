"""`pfea doctor`'s pieces that need no device or server: the report (areas, exit code, the one
line `pfea listen` prints), the config ranges, the calibration file checks, and the RealSense
check over a stand-in pyrealsense2 (no camera here; the stand-in answers the calls the check
makes, so what is tested is how the check reads a device's modes and names the fix)."""

from __future__ import annotations

import dataclasses
import importlib.machinery
import json
import sys
import types

import numpy as np
import pytest

from pfea_cli import config_check
from pfea_cli.config import Config, replace
from pfea_cli.doctor import camera, report, values
from pfea_cli.doctor.report import Context, fail, ok, skip, warn
from pfea_cli.perception.camera import look_at
from pfea_cli.perception.handeye import HandEyeResult, save_extrinsics

# --- report ---------------------------------------------------------------------------------


def test_only_names_known_areas_in_the_printed_order() -> None:
    assert report.parse_only("") == tuple(report.AREAS)
    assert report.parse_only("llm, audio") == ("audio", "llm")
    with pytest.raises(report.DoctorError, match="unknown area 'mic'.*known: config,audio"):
        report.parse_only("audio,mic")


def test_exit_code_is_one_only_for_a_cross() -> None:
    good = [ok("a", "x", "fine"), warn("a", "y", "look"), skip("a", "z", "unused")]
    assert report.exit_code(good) == 0
    assert report.exit_code([*good, fail("a", "w", "broken", "do this")]) == 1


def test_a_failure_the_config_does_not_need_is_only_a_warning() -> None:
    c = fail("llm", "round trip", "nothing answers", "start it", needed=False)
    assert c.status == "warn" and c.mark == "!" and c.fix == "start it"


def test_problems_line_names_each_fix_and_skips_what_is_fine() -> None:
    checks = [
        ok("audio", "input device", "pulse"),
        fail("asr", "weights", "/m has no model.bin", 'set [asr] model = "base"'),
        warn("tts", "voice", "joe cannot load; pfea speaks with 'espeak' instead", "pip x"),
        warn("llm", "models", "unused", needed=False),
    ]
    line = report.problems_line(checks)
    assert "\n" not in line
    assert '✗ asr weights: /m has no model.bin (fix: set [asr] model = "base")' in line
    assert "! tts voice" in line and "pip x" in line
    assert "pulse" not in line and "unused" not in line
    assert report.problems_line(checks[:1]) == ""


def test_a_check_that_raises_is_reported_not_raised(monkeypatch) -> None:
    def broken(ctx):
        raise RuntimeError("boom")

    monkeypatch.setattr(report, "area_checks", lambda area: broken)
    (c,) = report.run(Context(Config()), ["audio"])
    assert c.status == "fail" and "boom" in c.found and "--debug doctor --only audio" in c.fix


def test_as_dict_is_one_json_object() -> None:
    c = fail("llm", "api key", "$K is not set", "export K=<key>", latency_s=0.5)
    d = json.loads(json.dumps(c.as_dict()))
    assert d == {
        "area": "llm",
        "check": "api key",
        "status": "fail",
        "mark": "✗",
        "needed": True,
        "found": "$K is not set",
        "fix": "export K=<key>",
        "data": {"latency_s": 0.5},
    }


# --- config values --------------------------------------------------------------------------


def test_the_defaults_are_all_in_range() -> None:
    (c,) = values.checks(Context(Config()))
    n = len(config_check.RANGES) + len(values.RULES) + 1
    assert c.status == "ok" and f"{n} ranges and rules" in c.found


@pytest.mark.parametrize(
    ("section", "changes", "fix"),
    [
        ("audio", {"rate": 44100}, "set [audio] rate = 16000"),
        ("audio", {"chunk_s": 0.0}, "set [audio] chunk_s in range"),
        ("arm", {"home": (0.3, 0.0, 0.9)}, "set [arm] home to a point inside"),
        ("arm", {"max_speed": 50.0}, "set [arm] max_speed in range"),
        ("jaka", {"motion": "spline"}, 'set [jaka] motion to one of: "linear", "joint"'),
        ("camera", {"cx": 700.0}, "set [camera] cx to a pixel inside [camera] width"),
        ("agent", {"brain": "gpt"}, 'set [agent] brain to one of: "auto", "rules", "openai"'),
        ("daemon", {"scene": 99}, "set [daemon] scene to one of 1, 2"),
        ("llm", {"base_url": "open.bigmodel.cn"}, "set [llm] base_url to an http://"),
    ],
)
def test_an_out_of_range_value_is_a_cross_naming_its_key(section, changes, fix) -> None:
    # Built in code, past config.replace's own check: the doctor still names the key.
    base = Config()
    cfg = dataclasses.replace(
        base, **{section: dataclasses.replace(getattr(base, section), **changes)}
    )
    bad = [c for c in values.checks(Context(cfg)) if c.status == "fail"]
    assert len(bad) == 1, bad
    assert bad[0].fix.startswith(fix), bad[0].fix
    key = next(iter(changes))
    assert key in bad[0].found, key


def test_an_inverted_workspace_names_the_box_and_the_home_outside_it() -> None:
    base = Config()
    arm = dataclasses.replace(base.arm, workspace_min=(0.9, -0.45, 0.0))
    fixes = [c.fix for c in values.checks(Context(dataclasses.replace(base, arm=arm)))
             if c.status == "fail"]  # fmt: skip
    assert "set [arm] workspace_max above [arm] workspace_min on every axis" in fixes
    assert "set [arm] home to a point inside [arm] workspace_min .. workspace_max" in fixes


def test_known_names_match_the_modules_that_build_them() -> None:
    from pfea_cli.perception.engines import FRAME_ENGINES
    from pfea_cli.rigs.session import BRAINS

    assert values.BRAINS == BRAINS
    assert values.PERCEPTION_ENGINES == ("sim-mask", *FRAME_ENGINES)


# --- calibration ----------------------------------------------------------------------------


def _jaka(extrinsics: str = "") -> Config:
    cfg = replace(Config(), "arm", kind="jaka")
    return replace(cfg, "camera", extrinsics_file=extrinsics)


def _calibration(tmp_path, T, err_mm=0.8, err_deg=0.1, mode="eye_to_hand"):
    p = tmp_path / "extrinsics.json"
    save_extrinsics(p, HandEyeResult(mode, np.asarray(T), err_mm, err_deg, 16, np.eye(4)))
    return p


def _default_pose() -> np.ndarray:
    c = Config().camera
    return look_at(np.array(c.eye), np.array(c.target), np.array(c.up))


def test_a_good_calibration_reports_its_consistency(tmp_path) -> None:
    p = _calibration(tmp_path, _default_pose())
    c = camera.calibration(_jaka(str(p)), real=True)
    assert c.status == "ok", c
    assert "consistency 0.80 mm / 0.100 deg over 16 poses" in c.found
    assert "camera at (0.950, 0.000, 0.950) m" in c.found and "in view" in c.found


def test_a_calibration_beyond_tolerance_is_a_warning(tmp_path) -> None:
    p = _calibration(tmp_path, _default_pose(), err_mm=12.0)
    c = camera.calibration(_jaka(str(p)), real=True)
    assert c.status == "warn" and "pfea calibrate" in c.fix


def test_a_camera_looking_away_from_the_workspace_is_a_warning(tmp_path) -> None:
    away = look_at(np.array([0.5, 0.0, 0.3]), np.array([0.5, 0.0, 2.0]), np.array([1.0, 0, 0]))
    c = camera.calibration(_jaka(str(_calibration(tmp_path, away))), real=True)
    assert c.status == "warn" and "behind the camera" in c.found


@pytest.mark.parametrize(
    ("content", "why"),
    [
        ('{"mode": "eye_to_hand", "cam_to_world": [[1, 0', "is not JSON"),
        ('{"mode": "eye_in_hand", "cam_to_gripper": []}', "eye-in-hand"),
        ('{"cam_to_world": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}', "4 x 4"),
        ('{"cam_to_world": "identity"}', "not a matrix of numbers"),
        ("[1, 2, 3]", "no JSON object"),
    ],
)
def test_a_corrupt_calibration_file_is_a_cross_with_the_fix(tmp_path, content, why) -> None:
    p = tmp_path / "extrinsics.json"
    p.write_text(content)
    c = camera.calibration(_jaka(str(p)), real=True)
    assert c.status == "fail" and why in c.found, c
    assert "pfea calibrate" in c.fix and "[camera] extrinsics_file" in c.fix


def test_a_matrix_that_is_no_rigid_transform_is_a_cross(tmp_path) -> None:
    scaled = _default_pose() @ np.diag([2.0, 1.0, 1.0, 1.0])
    c = camera.calibration(_jaka(str(_calibration(tmp_path, scaled))), real=True)
    assert c.status == "fail" and "not orthonormal" in c.found and "pfea calibrate" in c.fix
    mirrored = _default_pose() @ np.diag([-1.0, 1.0, 1.0, 1.0])
    c = camera.calibration(_jaka(str(_calibration(tmp_path, mirrored))), real=True)
    assert c.status == "fail" and "reflection" in c.found


def test_the_real_arm_needs_a_calibration_the_sim_does_not(tmp_path) -> None:
    c = camera.calibration(_jaka(), real=True)
    assert c.status == "fail" and "pfea calibrate" in c.fix and "extrinsics_file" in c.fix
    assert camera.calibration(Config(), real=False).status == "skip"
    missing = replace(Config(), "camera", extrinsics_file=str(tmp_path / "nope.json"))
    c = camera.calibration(missing, real=False)
    assert c.status == "fail" and "not found" in c.found  # the sim camera reads it too


# --- RealSense over a stand-in pyrealsense2 --------------------------------------------------


class _Enum:
    def __init__(self, kind: str, name: str) -> None:
        self.text = f"{kind}.{name}"

    def __str__(self) -> str:
        return self.text


class _Profile:
    def __init__(self, stream: str, fmt: str, w: int, h: int, fps: int) -> None:
        self.mode = (stream, fmt, w, h, fps)

    def is_video_stream_profile(self) -> bool:
        return True

    def as_video_stream_profile(self) -> _Profile:
        return self

    def stream_type(self) -> _Enum:
        return _Enum("stream", self.mode[0])

    def format(self) -> _Enum:
        return _Enum("format", self.mode[1])

    def width(self) -> int:
        return self.mode[2]

    def height(self) -> int:
        return self.mode[3]

    def fps(self) -> int:
        return self.mode[4]


class _Device:
    def __init__(self, modes, usb: str = "3.2") -> None:
        self.sensors = [types.SimpleNamespace(get_stream_profiles=lambda: modes)]
        self.info = {"name": "Intel RealSense D435I", "serial_number": "123622270811"}
        self.info["usb_type_descriptor"] = usb

    def supports(self, key: str) -> bool:
        return key in self.info

    def get_info(self, key: str) -> str:
        return self.info[key]

    def query_sensors(self):
        return self.sensors


def _fake_rs(monkeypatch, devices) -> None:
    rs = types.ModuleType("pyrealsense2")
    rs.__spec__ = importlib.machinery.ModuleSpec("pyrealsense2", None)
    rs.camera_info = types.SimpleNamespace(
        name="name", serial_number="serial_number", usb_type_descriptor="usb_type_descriptor"
    )
    rs.context = lambda: types.SimpleNamespace(query_devices=lambda: devices)
    monkeypatch.setitem(sys.modules, "pyrealsense2", rs)


D435_MODES = [
    _Profile("color", "rgb8", 640, 480, 30),
    _Profile("color", "rgb8", 1280, 720, 30),
    _Profile("depth", "z16", 640, 480, 30),
    _Profile("depth", "z16", 1280, 720, 30),
]


def test_realsense_serial_and_the_modes_config_asks_for(monkeypatch) -> None:
    _fake_rs(monkeypatch, [_Device(D435_MODES)])
    c = camera.realsense(Context(_jaka()), needed=True)
    assert c.status == "ok", c
    assert "serial 123622270811 (USB 3.2)" in c.found and "640x480@30" in c.found


def test_realsense_without_the_configured_mode_names_the_sizes_it_has(monkeypatch) -> None:
    _fake_rs(monkeypatch, [_Device(D435_MODES)])
    cfg = replace(_jaka(), "camera", width=800, height=600)
    c = camera.realsense(Context(cfg), needed=True)
    assert c.status == "fail" and "640x480, 1280x720" in c.found
    assert "[camera] width / height" in c.fix


def test_realsense_on_usb2_is_a_warning_and_none_plugged_in_a_cross(monkeypatch) -> None:
    _fake_rs(monkeypatch, [_Device(D435_MODES, usb="2.1")])
    assert camera.realsense(Context(_jaka()), needed=True).status == "warn"
    _fake_rs(monkeypatch, [])
    c = camera.realsense(Context(_jaka()), needed=True)
    assert c.status == "fail" and "USB 3" in c.fix


def test_without_pyrealsense2_a_real_arm_gets_the_install_command(monkeypatch) -> None:
    monkeypatch.setitem(sys.modules, "pyrealsense2", None)  # find_spec: not installed
    c = camera.realsense(Context(_jaka()), needed=True)
    assert c.status == "fail" and c.fix.startswith("pip install pyrealsense2")
    assert camera.realsense(Context(Config()), needed=False).status == "skip"
    asked = Context(Config(), explicit=frozenset({"camera"}))
    assert camera.realsense(asked, needed=False).status == "warn"

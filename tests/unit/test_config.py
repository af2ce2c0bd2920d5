"""config.toml <-> pfea_cli/config.py: the documented file equals the defaults; loading errors."""

from __future__ import annotations

import dataclasses
import tomllib
from pathlib import Path

import pytest
from typer.testing import CliRunner

from pfea_cli import config as config_mod
from pfea_cli.cli.main import app
from pfea_cli.config import Config, ConfigError
from pfea_cli.config_toml import config_toml, field_docs
from pfea_cli.resources import data_path
from tests.support.cli import flat

CONFIG_TOML = data_path("config.toml")
REGENERATE = "regenerate it: pfea config --dump --comments --defaults > config.toml"


def write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "pfea.toml"
    p.write_text(text, encoding="utf-8")
    return p


# ---------------------------------------------------------------- config.toml stays in sync


def test_config_toml_loads_to_the_defaults() -> None:
    assert config_mod.load(CONFIG_TOML) == Config(), f"config.toml != config.py; {REGENERATE}"


def test_config_toml_lists_every_section_and_key() -> None:
    raw = tomllib.loads(CONFIG_TOML.read_text(encoding="utf-8"))
    cfg = Config()
    sections = {f.name for f in dataclasses.fields(cfg)}
    assert set(raw) == sections, REGENERATE
    for name in sections:
        keys = {f.name for f in dataclasses.fields(getattr(cfg, name))}
        assert set(raw[name]) == keys, f"[{name}] keys differ; {REGENERATE}"


def test_config_toml_is_the_generated_text() -> None:
    """Comments too: every documented field's docstring is in config.toml."""
    text = CONFIG_TOML.read_text(encoding="utf-8")
    assert text == config_toml(Config(), comments=True), REGENERATE


def test_docstrings_are_read_from_the_source() -> None:
    docs = field_docs()
    assert docs["SimSettings"]["time_step_s"] == "Physics step, seconds."
    assert "\n" in docs["JakaSettings"]["tool_yaw_offset_deg"]  # multi-line, dedented
    assert not docs["JakaSettings"]["tool_yaw_offset_deg"].splitlines()[1].startswith(" ")
    assert "solver_iterations" not in docs["SimSettings"]  # undocumented fields get no comment


def test_dump_round_trips_non_default_values(tmp_path: Path) -> None:
    cfg = config_mod.replace(Config(), "sim", time_step_s=1 / 480, gui=True, solver_iterations=7)
    cfg = config_mod.replace(cfg, "camera", eye=(1.0, -0.25, 2.5), extrinsics_file='C:\\a "b"\tc')
    cfg = config_mod.replace(cfg, "daemon", stop_words=("stop", "arrête"))
    assert config_mod.load(write(tmp_path, config_toml(cfg))) == cfg
    assert config_mod.load(write(tmp_path, config_toml(cfg, comments=True))) == cfg


# ---------------------------------------------------------------- loading errors


def test_a_partial_file_overrides_only_its_keys(tmp_path: Path) -> None:
    cfg = config_mod.load(write(tmp_path, "[arm]\nmax_speed = 1\nhome = [0.3, 0.1, 0.4]\n"))
    assert cfg.arm.max_speed == 1.0 and isinstance(cfg.arm.max_speed, float)
    assert cfg.arm.home == (0.3, 0.1, 0.4)
    assert cfg.sim == Config().sim


def test_unknown_key_is_named(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match=r"sim\.gravity") as err:
        config_mod.load(write(tmp_path, "[sim]\ngravity = 9.8\n"))
    assert "grasp_assist" in str(err.value)  # lists the known keys


def test_unknown_section_is_named(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="'simulator'"):
        config_mod.load(write(tmp_path, "[simulator]\ngui = true\n"))


@pytest.mark.parametrize(
    "text, where",
    [
        ('[sim]\ngui = "yes"\n', "sim.gui"),
        ("[camera]\nwidth = 640.5\n", "camera.width"),
        ("[camera]\nwidth = true\n", "camera.width"),
        ("[camera]\neye = [1.0, 2.0]\n", "camera.eye"),
        ("[camera]\neye = 1.0\n", "camera.eye"),
        ("[arm]\nkind = 3\n", "arm.kind"),
        ("[daemon]\nstop_words = [1, 2]\n", "daemon.stop_words"),
        ("sim = 3\n", "sim"),
    ],
)
def test_wrong_types_are_errors(tmp_path: Path, text: str, where: str) -> None:
    with pytest.raises(ConfigError, match=where.replace(".", r"\.")):
        config_mod.load(write(tmp_path, text))


@pytest.mark.parametrize("value", ['"fast"', "true"])
def test_float_fields_reject_non_numbers(tmp_path: Path, value: str) -> None:
    with pytest.raises(ConfigError, match=r"arm\.max_speed"):
        config_mod.load(write(tmp_path, f"[arm]\nmax_speed = {value}\n"))


def test_malformed_toml_names_the_line(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="line 2"):
        config_mod.load(write(tmp_path, "[sim]\ngui = \n"))


# ---------------------------------------------------------------- which file


def test_no_file_means_defaults(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("PFEA_CONFIG", raising=False)
    assert config_mod.load() == Config()


def test_pfea_config_env_var_picks_the_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("PFEA_CONFIG", str(write(tmp_path, "[daemon]\nscene = 9\n")))
    assert config_mod.load().daemon.scene == 9
    other = tmp_path / "other.toml"
    other.write_text("[daemon]\nscene = 2\n")
    assert config_mod.load(other).daemon.scene == 2  # an explicit path wins


def test_pfea_config_pointing_nowhere_says_how_to_fix(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("PFEA_CONFIG", str(tmp_path / "missing.toml"))
    with pytest.raises(ConfigError, match="PFEA_CONFIG"):
        config_mod.load()


# ---------------------------------------------------------------- pfea config --dump


def test_cli_dump_prints_the_effective_config(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("PFEA_CONFIG", str(write(tmp_path, "[arm]\nmax_speed = 0.25\n")))
    r = CliRunner().invoke(app, ["config", "--dump"])
    assert r.exit_code == 0, r.output
    dumped = config_mod.load(write(tmp_path, r.stdout))
    assert dumped.arm.max_speed == 0.25
    assert dumped == config_mod.replace(Config(), "arm", max_speed=0.25)

    r = CliRunner().invoke(app, ["config", "--dump", "--comments", "--defaults"])
    assert r.exit_code == 0, r.output
    assert r.stdout == config_toml(Config(), comments=True)


def test_cli_config_error_is_one_line_exit_2(tmp_path: Path) -> None:
    bad = write(tmp_path, "sim = 3\n")
    r = CliRunner().invoke(app, ["--config", str(bad), "config", "--dump"])
    assert r.exit_code == 2
    assert "error: [sim] must be a table" in flat(r.output)  # escaped once, shown verbatim
    assert "Traceback" not in r.output


# ---------------------------------------------------------------- issue 15 item 5: ranges


@pytest.mark.parametrize(
    "text, message",
    [
        ("[arm]\nmax_speed = 0\n", "arm.max_speed must be > 0 and <= 10, got 0.0"),
        ("[arm]\nmax_speed = -1\n", "arm.max_speed must be > 0 and <= 10, got -1.0"),
        ("[arm]\nmax_speed = inf\n", "arm.max_speed must be a finite number, got inf"),
        ("[arm]\nmax_joint_speed = nan\n", "arm.max_joint_speed must be a finite number, got nan"),
        ("[camera]\nwidth = 0\n", "camera.width must be >= 16 and <= 8192, got 0"),
        ("[camera]\nheight = 100000\n", "camera.height must be >= 16 and <= 8192, got 100000"),
        ("[camera]\nfx = 0\n", "camera.fx must be > 0, got 0.0"),
        ("[sim]\ntime_step_s = 0\n", "sim.time_step_s must be > 0 and <= 0.1, got 0.0"),
        ("[sim]\nsettle_steps = -3\n", "sim.settle_steps must be >= 0 and <= 100000, got -3"),
        ("[agent]\nmax_attempts = 0\n", "agent.max_attempts must be >= 1 and <= 100, got 0"),
        ("[llm]\ntimeout_s = -5\n", "llm.timeout_s must be > 0, got -5.0"),
        ("[audio]\nrate = 0\n", "audio.rate must be >= 8000 and <= 192000, got 0"),
        ("[audio]\nchunk_s = 0\n", "audio.chunk_s must be > 0 and <= 1, got 0.0"),
        ("[jaka]\ncommand_port = 0\n", "jaka.command_port must be >= 1 and <= 65535, got 0"),
        (
            "[perception]\nscore_threshold = 1.5\n",
            "perception.score_threshold must be >= 0 and <= 1, got 1.5",
        ),
        ("[camera]\nnear_m = 5.0\n", "camera.near_m must be < camera.far_m, got 5.0 and 3.0"),
        (
            "[arm]\nworkspace_min = [0.9, 0.0, 0.0]\n",
            "arm.workspace_min must be below arm.workspace_max on every axis, "
            "got [0.9, 0.0, 0.0] and [0.85, 0.45, 0.6]",
        ),
        (
            "[arm]\nhome = [nan, 0.0, 0.4]\n",
            "arm.home must be a finite number, got (nan, 0.0, 0.4)",
        ),
    ],
)
def test_values_out_of_range_are_one_line_errors(tmp_path: Path, text: str, message: str) -> None:
    with pytest.raises(ConfigError) as err:
        config_mod.load(write(tmp_path, text))
    assert str(err.value) == message


def test_every_default_lies_in_its_range_and_every_number_has_one() -> None:
    from pfea_cli import config_check

    cfg = Config()
    numeric = set()
    for section in dataclasses.fields(cfg):
        settings = getattr(cfg, section.name)
        config_check.check(section.name, settings)  # the defaults pass
        for f in dataclasses.fields(settings):
            value = getattr(settings, f.name)
            if isinstance(value, (int, float)) and not isinstance(value, bool):
                numeric.add(f"{section.name}.{f.name}")
    missing = numeric - set(config_check.RANGES) - config_check.UNBOUNDED
    assert not missing, f"give these settings a range in pfea_cli/config_check.py: {missing}"
    assert set(config_check.RANGES) <= numeric, set(config_check.RANGES) - numeric
    for text in config_check.RANGES.values():
        assert config_check.conditions(text)


def test_replace_checks_the_changed_section() -> None:
    with pytest.raises(ConfigError, match=r"jaka\.command_port must be >= 1"):
        config_mod.replace(Config(), "jaka", command_port=70000)
    assert config_mod.replace(Config(), "jaka", command_port=10002).jaka.command_port == 10002


def test_a_non_utf8_file_is_one_line(tmp_path: Path) -> None:
    p = tmp_path / "latin1.toml"
    p.write_bytes('[tts]\nvoice = "café"\n'.encode("latin-1"))
    with pytest.raises(ConfigError) as err:
        config_mod.load(p)
    assert str(err.value) == f"{p}: not UTF-8 text (byte 18); save the file as UTF-8"


def test_huge_and_deeply_nested_toml_is_one_line(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="more than 4,300 digits"):
        config_mod.load(write(tmp_path, "[daemon]\nseed = " + "9" * 5000 + "\n"))
    with pytest.raises(ConfigError, match="nested too deeply"):
        config_mod.load(write(tmp_path, "a = " + "[" * 5000 + "\n"))


def test_an_unreadable_file_is_one_line(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    p = write(tmp_path, "[sim]\ngui = false\n")

    def denied(self, *args, **kwargs):
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(Path, "read_text", denied)
    with pytest.raises(ConfigError) as err:
        config_mod.load(p)
    assert (
        str(err.value) == f"{p}: cannot read it (Permission denied); check the path and permissions"
    )


def test_pfea_run_with_a_zero_speed_is_one_line_exit_2(tmp_path: Path) -> None:
    bad = write(tmp_path, "[arm]\nmax_speed = 0\n")
    r = CliRunner().invoke(app, ["--config", str(bad), "run", "put the apple on the plate"])
    assert r.exit_code == 2
    assert "error: arm.max_speed must be > 0 and <= 10, got 0.0" in flat(r.output)
    assert (
        "Traceback" not in r.output and r.exception is None or isinstance(r.exception, SystemExit)
    )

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

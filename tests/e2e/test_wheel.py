"""The wheel works without the repository: build it, install it into a fresh venv, and run the
main job and the embedded voice from another directory with that venv's `pfea`."""

from __future__ import annotations

import importlib.util
import json
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow

SHIPPED = (
    "pfea_cli/py.typed",
    "pfea_cli/_data/config.toml",
    "pfea_cli/_data/prompts/planner.md",
    "pfea_cli/_data/prompts/examples/planner.md",
    "pfea_cli/_data/voices/joe.toml",
    "pfea_cli/knowledge/catalog.toml",
    "pfea_cli/sim/scenes.toml",
    "pfea_cli/sim/tasks.toml",
    "pfea_cli/sim/tasks_real.toml",
)


def repository() -> Path:
    for parent in Path(__file__).resolve().parents:
        if (parent / "pyproject.toml").is_file():
            return parent
    raise AssertionError(f"no pyproject.toml above {__file__}")


def run(args: list[str | Path], cwd: Path) -> subprocess.CompletedProcess[str]:
    # No PYTHONPATH: the venv must import its own copy of pfea, not a checkout's.
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    return subprocess.run(
        [str(a) for a in args], cwd=cwd, env=env, capture_output=True, text=True, timeout=600
    )


@pytest.fixture(scope="module")
def venv(tmp_path_factory: pytest.TempPathFactory) -> Path:
    if importlib.util.find_spec("hatchling") is None:
        pytest.fail("hatchling is missing: pip install -e '.[test]'")
    root = tmp_path_factory.mktemp("wheel")
    built = run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            "--no-deps",
            "--no-build-isolation",
            "-w",
            root,
            ".",
        ],
        cwd=repository(),
    )
    assert built.returncode == 0, built.stderr
    (wheel,) = root.glob("pfea_cli-*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    assert [n for n in SHIPPED if n not in names] == []
    env = root / "venv"
    made = run([sys.executable, "-m", "venv", "--system-site-packages", env], cwd=root)
    assert made.returncode == 0, made.stderr
    # --force-reinstall: a pfea of the same version may be installed (editable) outside the venv.
    pip = [env / "bin" / "python", "-m", "pip", "install", "-q", "--no-deps", "--force-reinstall"]
    installed = run([*pip, wheel], cwd=root)
    assert installed.returncode == 0, installed.stderr
    return env


def test_the_venv_imports_the_wheel(venv: Path, tmp_path: Path) -> None:
    code = (
        "import pfea_cli, pfea_cli.resources as r; print(pfea_cli.__file__, r.data_path('voices'))"
    )
    r = run([venv / "bin" / "python", "-c", code], cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    package, voices = (Path(p) for p in r.stdout.split())
    assert package.is_relative_to(venv), package
    assert voices == package.parent / "_data" / "voices"


def test_run_from_another_directory(venv: Path, tmp_path: Path) -> None:
    instruction = "Place all the fruits into the red plate"
    r = run([venv / "bin" / "pfea", "run", "--scene", "5", instruction, "--json"], cwd=tmp_path)
    assert r.returncode == 0, r.stdout + r.stderr
    result = json.loads(r.stdout.strip().splitlines()[-1])
    assert result["exit_success"] is True and result["true_goal"]["holds"] is True


def test_say_finds_its_voice(venv: Path, tmp_path: Path) -> None:
    r = run([venv / "bin" / "pfea", "say", "--out", "x.wav", "hi"], cwd=tmp_path)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "piper:" in r.stdout
    assert (tmp_path / "x.wav").stat().st_size > 1000

"""A bench run survives its own death: every finished episode is in trials.jsonl at once; a
runner killed (SIGKILL) or interrupted (Ctrl-C) after some episodes is resumed with
`pfea bench --resume DIR`, which runs only the missing ones and ends with the same totals as
an uninterrupted run; Ctrl-C leaves a valid partial report."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from typer.testing import CliRunner

from pfea_cli.cli.main import app

ROOT = Path(__file__).resolve().parents[2]
# Two tasks pfea must refuse (nothing moves): short episodes.
ARGS = [
    "bench",
    "--tasks",
    str(ROOT / "tests/corpus/tuned/scene01.toml"),
    "--only",
    "c01-005,c01-007",
    "--trials",
    "10",
    "--agents",
    "pfea",
    "--workers",
    "1",
]
TOTAL = 20
"""Refusals take ~0.4 s each: 20 leave time to stop the run after 2 even on a fast machine."""
KEPT = ("task", "trial", "seed", "success", "attempts", "message", "error")


def _lines(out: Path) -> int:
    path = out / "trials.jsonl"
    return len(path.read_text().splitlines()) if path.exists() else 0


def _start_and_stop(out: Path, sig: int, after: int = 2) -> subprocess.Popen:
    """Start the CLI, send `sig` once `after` episodes are in trials.jsonl; the finished process."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "pfea_cli.cli.main", *ARGS, "--out", str(out)],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        # as from a terminal: a test run started in the background inherits SIGINT ignored
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    deadline = time.monotonic() + 600
    while _lines(out) < after and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    assert proc.poll() is None, f"the run ended before it could be stopped: {proc.stdout.read()}"
    os.kill(proc.pid, sig)
    proc.wait(120)
    return proc


def _trials(out: Path) -> list[dict]:
    return json.loads((out / "trials.json").read_text())["trials"]


def _outcomes(trials: list[dict]) -> list[tuple]:
    return sorted(tuple(str(t[k]) for k in KEPT) for t in trials)


def _resume(out: Path) -> None:
    result = CliRunner().invoke(app, ["bench", "--resume", str(out), "--workers", "1"])
    assert result.exit_code == 0, result.output


def _straight_run(tmp_path: Path) -> list[dict]:
    out = tmp_path / "straight"
    result = CliRunner().invoke(app, [*ARGS, "--out", str(out)])
    assert result.exit_code == 0, result.output
    return _trials(out)


def test_killed_run_resumes_with_only_the_missing_episodes(tmp_path):
    out = tmp_path / "killed"
    proc = _start_and_stop(out, signal.SIGKILL)
    assert proc.returncode == -signal.SIGKILL
    before = _lines(out)
    assert 2 <= before < TOTAL
    _resume(out)
    trials = _trials(out)
    assert len(trials) == TOTAL
    assert len({(t["task"], t["trial"]) for t in trials}) == TOTAL
    sessions = json.loads((out / "run.json").read_text())["sessions"]
    assert sessions[-1]["episodes"] == TOTAL - before  # only the missing ones ran
    assert "Partial" not in (out / "report.md").read_text()
    assert _outcomes(trials) == _outcomes(_straight_run(tmp_path))


def test_ctrl_c_leaves_a_valid_partial_report_and_resume_finishes_it(tmp_path):
    out = tmp_path / "interrupted"
    proc = _start_and_stop(out, signal.SIGINT)
    output = proc.stdout.read()
    assert proc.returncode == 130, output
    assert f"--resume {out}` runs the rest" in output
    data = json.loads((out / "trials.json").read_text())
    done = len(data["trials"])
    assert 2 <= done < TOTAL and data["status"].startswith("Partial")
    report = (out / "report.md").read_text()
    assert f"Partial: {done} of {TOTAL} episodes" in report and "## Time" in report
    _resume(out)
    data = json.loads((out / "trials.json").read_text())
    assert len(data["trials"]) == TOTAL and data["status"] == "complete"


def test_resume_of_a_directory_without_a_run_is_one_line(tmp_path):
    result = CliRunner().invoke(app, ["bench", "--resume", str(tmp_path)])
    assert result.exit_code == 1
    assert "holds no run.json" in result.output

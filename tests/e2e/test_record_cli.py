"""`pfea run --record`, `pfea bench --record failures` and `pfea snapshot` through the CLI."""

from __future__ import annotations

import re

import pytest
from typer.testing import CliRunner

from pfea_cli.cli.main import app
from tests.support.cli import flat
from tests.unit.test_video import decode

SMALL = '[record]\nfps = 4.0\nwidth = 160\nheight = 120\nview = "both"\nhold_s = 0.5\n'


@pytest.fixture
def small(tmp_path):
    p = tmp_path / "config.toml"
    p.write_text(SMALL)
    return p


def _pfea(*args):
    return CliRunner().invoke(app, [str(a) for a in args])


def test_run_records_a_video_of_the_episode(tmp_path, small):
    video = tmp_path / "episode.mp4"
    result = _pfea("--config", small, "run", "--scene", "3", "--yes", "--record", video,
                   "Put the red block in the red bowl")  # fmt: skip
    assert result.exit_code == 0, result.output
    frames = int(re.search(r"video: .*episode\.mp4 \((\d+) frames\)", flat(result.output))[1])
    got = decode(video)
    assert len(got) == frames > 20  # ~6 s of motion at 4 frames per second
    assert got[0].shape == (120, 320, 3)


def test_run_refuses_a_video_it_cannot_write(tmp_path, small):
    result = _pfea("--config", small, "run", "--scene", "3", "--record", tmp_path / "x.mov",
                   "Put the red block in the red bowl")  # fmt: skip
    assert result.exit_code == 2
    assert "cannot write 'x.mov': name a .mp4, .webm, .avi, .gif file" in flat(result.output)


def test_bench_links_a_playable_video_for_each_failure(tmp_path, small):
    """p03 (blocks into matching bowls): the blind LLM+CLIP baseline fails it every time, pfea
    does it; with --record failures only the failure gets a video, linked from report.md."""
    out = tmp_path / "bench"
    run = ["--only", "p03", "--trials", "1", "--workers", "1", "--agents", "pfea,llm-clip"]
    result = _pfea("--config", small, "bench", *run, "--record", "failures", "--out", out)
    assert result.exit_code == 0, result.output
    report = (out / "report.md").read_text()
    links = re.findall(r"video: \[(videos/[^\]]+)\]\(\1\)", report)
    assert len(links) == 1 and links[0].startswith("videos/p03-llm-clip-t0-s")
    line = next(ln for ln in report.splitlines() if links[0] in ln)
    assert line.startswith("- llm-clip p03 trial 0")
    assert sorted(p.name for p in (out / "videos").iterdir()) == [links[0].split("/")[1]]
    frames = decode(out / links[0])
    assert len(frames) >= 3 and frames[0].shape == (120, 320, 3)  # it moves nothing here


def test_bench_refuses_an_unknown_record_mode(tmp_path):
    result = _pfea("bench", "--only", "p03", "--record", "sometimes", "--out", tmp_path)
    assert result.exit_code == 2
    assert "unknown --record 'sometimes'; use none, failures, all" in flat(result.output)


def test_snapshot_draws_the_detections(tmp_path):
    import cv2

    png = tmp_path / "scene.png"
    said = "put the red block in the blue bowl"
    result = _pfea("snapshot", "--scene", "3", "--instruction", said, "--out", png)
    assert result.exit_code == 0, result.output
    out = flat(result.output)
    assert "red block at (+0.41, +0.12, +0.02) m" in out and "(source)" in out
    assert "blue bowl at" in out and "(target)" in out
    assert "sim-mask sees 6 object(s)" in out
    img = cv2.imread(str(png))
    assert img.shape[1] == 640 and img.shape[0] > 480  # the camera image and the legend


def test_snapshot_without_weights_says_how_to_get_them(tmp_path):
    result = _pfea("snapshot", "--scene", "3", "--perception", "owlv2", "--out", tmp_path / "x.png")
    assert result.exit_code == 1
    assert "set [perception] model" in flat(result.output)
    assert len(result.output.strip().splitlines()) <= 2  # one line (rich may wrap it)


def test_the_report_puts_the_video_next_to_the_replay_command():
    from pfea_cli.bench import report
    from pfea_cli.sim.tasks import get_task

    task = get_task("p03")
    rec = {"task": "p03", "agent": "pfea", "trial": 2, "seed": 7, "success": False,
           "message": "", "problems": ["the red block is not in the red bowl"],
           "video": "videos/p03-pfea-t2-s7.mp4"}  # fmt: skip
    (line,) = [ln for ln in report._failures([rec], [task]) if ln.startswith("- ")]
    assert line.endswith(
        "replay: `pfea run --task p03 --seed 7 'Place each block into the bowl that matches its "
        "color'` — video: [videos/p03-pfea-t2-s7.mp4](videos/p03-pfea-t2-s7.mp4)"
    )

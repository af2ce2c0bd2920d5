"""`pfea replay` of Piper saying "Put the pair on the plate." (with room noise and silences),
through the embedded Whisper base: in scene 4 (a pear in view) the pear goes on the plate, with
the scene's words in Whisper's prompt (it then hears 'pear') and without them (it hears 'pair',
and near-miss hearing takes the pear); in scene 5 (no pear) pfea says so and nothing moves."""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

from pfea_cli.cli.main import app
from tests.support.voice import CACHE, instruction_wav

pytest.importorskip("pfea_cli.rigs.session")


@pytest.fixture(scope="module")
def pair_wav(tmp_path_factory):
    return instruction_wav(
        tmp_path_factory.mktemp("pair") / "pair.wav", "Put the pair on the plate."
    )


def replay(tmp_path, wav, scene: int, bias: bool) -> dict:
    cfg = tmp_path / "config.toml"
    cfg.write_text(
        f'[asr]\nmodel = "base"\ncache_dir = "{CACHE}"\nbias_with_scene = {str(bias).lower()}\n'
    )
    args = ["--config", str(cfg), "replay", str(wav), "--scene", str(scene), "--json"]
    r = CliRunner().invoke(app, [*args, "--out", str(tmp_path / "replies.wav")])
    assert r.exit_code in (0, 1), r.output
    return json.loads(r.output[r.output.index("{") :])  # pybullet prints a banner first


@pytest.mark.slow
@pytest.mark.parametrize("bias", [True, False], ids=["biased", "unbiased"])
def test_pair_in_a_scene_with_a_pear_is_carried_out(tmp_path, pair_wav, bias) -> None:
    result = replay(tmp_path, pair_wav, 4, bias)
    heard = result["transcripts"][0]["text"].lower()
    assert result["success"] is True, result
    assert any("placed the pear on the plate" in line.lower() for line in result["replies"])
    if "pair" in heard:  # Whisper heard 'pair': the agent says which object it took
        assert "I heard 'pair' — taking the pear." in result["replies"]
    else:
        assert "pear" in heard


@pytest.mark.slow
def test_pair_in_a_scene_without_a_pear_refuses_without_moving(tmp_path, pair_wav) -> None:
    result = replay(tmp_path, pair_wav, 5, True)
    assert result["success"] is False and result["results"] == [False]
    assert result["replies"] == ["I don't see a pear"], result["replies"]

"""`pfea asr-bench`'s parts: the suite, the noise mixing, the scoring (the run through the CLI is
tests/e2e/test_asr_bench_cli.py)."""

from __future__ import annotations

import numpy as np

from pfea_cli.bench import asr as bench


def test_suite_is_the_paper_instructions_and_paraphrases() -> None:
    full = bench.suite()
    assert len(full) == 30 and sum(c.id.startswith("x") for c in full) == 10
    assert [c.id for c in bench.suite(quick=True)] == list(bench.QUICK)


def test_noise_is_mixed_at_the_asked_snr_with_silences_around() -> None:
    rng = np.random.default_rng(0)
    speech = np.sin(np.arange(16000) / 5.0).astype(np.float32)
    for noise in ("pink", "white"):
        mixed = bench.compose(speech, 5.0, noise, seed=1)
        lead = int(bench.LEAD_S * bench.RATE)
        assert len(mixed) == lead + 16000 + int(bench.TRAIL_S * bench.RATE)
        noise_rms = np.sqrt(np.mean(mixed[:lead] ** 2))
        voice_rms = bench.speech_rms(mixed[lead : lead + 16000])  # speech + noise
        assert 4.0 < 20 * np.log10(voice_rms / noise_rms) < 7.5
    assert abs(np.sqrt(np.mean(bench.pink(48000, rng) ** 2)) - 1.0) < 1e-6


def test_word_errors() -> None:
    assert bench.word_errors("Put the pear on the plate", "put the pair on the plate.") == (1, 6)
    assert bench.word_errors("Put all the daily-use items", "Put all the daily use items") == (0, 6)
    assert bench.word_errors("Stack the blocks", "") == (3, 3)

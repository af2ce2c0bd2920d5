"""The benchmark report's LLM section: calls, tokens and seconds per episode."""

from __future__ import annotations

from pfea_cli.bench.llm_usage import llm_section


def usage(calls: int, cached: int | None = 700) -> dict:
    return {"calls": calls, "prompt_tokens": 1000 * calls, "completion_tokens": 60 * calls,
            "cached_tokens": cached, "seconds": 100.0 * calls,
            "by_role": {"planner": {"calls": calls}}}  # fmt: skip


def test_no_llm_no_section():
    assert llm_section([{"agent": "pfea", "llm": {"calls": 0}}, {"agent": "pfea"}]) == ""


def test_medians_max_and_roles_per_agent():
    text = llm_section([{"agent": "pfea", "llm": usage(1)}, {"agent": "pfea", "llm": usage(3)},
                        {"agent": "pfea", "llm": usage(2, None)}])  # fmt: skip
    row = next(line for line in text.splitlines() if line.startswith("| pfea"))
    cells = [c.strip() for c in row.strip("|").split("|")]
    assert cells[:6] == ["pfea", "3", "2 (3)", "6 / 0 / 0", "2000", "120"]
    assert cells[6] == "700 (not all reported)" and cells[7] == "200"

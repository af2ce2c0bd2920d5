"""The LLM's share of a benchmark: calls, tokens and seconds per episode (records' `llm`)."""

from __future__ import annotations

from statistics import median
from typing import Any


def _med(values: list[float]) -> str:
    return f"{median(values):.0f}" if values else "—"


def llm_section(records: list[dict[str, Any]]) -> str:
    """A markdown section for the episodes that called an LLM ('' when none did)."""
    used = [r for r in records if (r.get("llm") or {}).get("calls")]
    if not used:
        return ""
    lines = [
        "",
        "## LLM use per episode",
        "",
        "| agent | episodes | calls: median (max) | planner / converter / evaluator calls | "
        "prompt tokens | completion tokens | cached prompt tokens | LLM s |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for agent in sorted({r["agent"] for r in used}):
        rs = [r["llm"] for r in used if r["agent"] == agent]
        calls = [u["calls"] for u in rs]
        roles = [
            str(sum(u.get("by_role", {}).get(role, {}).get("calls", 0) for u in rs))
            for role in ("planner", "converter", "evaluator")
        ]

        def tokens(key: str, rs: list[dict[str, Any]] = rs) -> str:
            known = [u[key] for u in rs if u.get(key) is not None]
            return _med(known) + ("" if len(known) == len(rs) else " (not all reported)")

        lines.append(
            f"| {agent} | {len(rs)} | {_med(calls)} ({max(calls)}) | {' / '.join(roles)} | "
            f"{tokens('prompt_tokens')} | {tokens('completion_tokens')} | "
            f"{tokens('cached_tokens')} | {_med([u['seconds'] for u in rs])} |"
        )
    lines += ["", "Medians over the episodes that called an LLM; calls in all, by role."]
    return "\n".join(lines) + "\n"

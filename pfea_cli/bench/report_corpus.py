"""The corpus report (issue 12): each part (tuned, heldout) on its own, with success and false
Done per agent, per kind of task and per tag. The held-out part measures generalisation, so
it is reported in aggregate only: no instructions, replies or per-task rows."""

from __future__ import annotations

from collections import defaultdict
from statistics import mean
from typing import Any

from pfea_cli.sim.tasks import Task

KINDS = ("", "refuse", "ask")
"""A task with a goal, one to refuse, one to ask about."""
BLIND_PARTS = ("heldout",)
"""Parts whose tasks are never shown one by one."""


def is_blind(task: Task | None) -> bool:
    return task is not None and task.part in BLIND_PARTS


def _pct(v: float | None) -> str:
    return "—" if v is None else f"{100 * v:.0f}%"


def _rate(records: list[dict[str, Any]], key: str) -> float | None:
    return mean(float(r.get(key, False)) for r in records) if records else None


def _parts(tasks: list[Task]) -> list[str]:
    return list(dict.fromkeys(t.part or "all" for t in tasks))


def part_summary(
    records: list[dict[str, Any]], tasks: list[Task], agents: list[str]
) -> dict[str, dict[str, dict[str, Any]]]:
    """Per part (or 'all'), per agent: episodes, success, false Done, by kind of task."""
    part_of = {t.id: t.part or "all" for t in tasks}
    expect_of = {t.id: t.expect for t in tasks}
    out: dict[str, dict[str, dict[str, Any]]] = {}
    for part in _parts(tasks):
        out[part] = {}
        for agent in agents:
            rs = [r for r in records if part_of.get(r["task"]) == part and r["agent"] == agent]
            kind = {k: [r for r in rs if expect_of.get(r["task"]) == k] for k in KINDS}
            out[part][agent] = {
                "tasks": len({r["task"] for r in rs}),
                "episodes": len(rs),
                "success": _rate(rs, "success"),
                "false_done": sum(1 for r in rs if r.get("false_done")),
                "false_done_rate": _rate(rs, "false_done"),
                "goal_success": _rate(kind[""], "success"),
                "refuse_success": _rate(kind["refuse"], "success"),
                "ask_success": _rate(kind["ask"], "success"),
                "planning": _rate(rs, "planning_success"),
                "errors": sum(1 for r in rs if r.get("error")),
            }
    return out


def false_done(records: list[dict[str, Any]]) -> dict[str, Any]:
    """False Done episodes in total and per task (tasks with none are left out), per agent."""
    total: dict[str, int] = defaultdict(int)
    per_task: dict[str, dict[str, int]] = defaultdict(lambda: defaultdict(int))
    for r in records:
        total.setdefault(r["agent"], 0)
        if r.get("false_done"):
            total[r["agent"]] += 1
            per_task[r["task"]][r["agent"]] += 1
    return {"total": dict(total), "tasks": {t: dict(a) for t, a in per_task.items()}}


def corpus_sections(
    records: list[dict[str, Any]],
    tasks: list[Task],
    agents: list[str],
    agg: dict[tuple[str, str], dict[str, float]],
) -> list[str]:
    summary = part_summary(records, tasks, agents)
    lines = [
        "## Parts",
        "",
        "| Part | Agent | Tasks | Episodes | Success | False Done | goal tasks | refuse | ask |"
        " planning | errors |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for part, by_agent in summary.items():
        for agent, s in by_agent.items():
            lines.append(
                f"| **{part}** | {agent} | {s['tasks']} | {s['episodes']} "
                f"| **{_pct(s['success'])}** | {s['false_done']} ({_pct(s['false_done_rate'])})"
                f" | {_pct(s['goal_success'])}"
                f" | {_pct(s['refuse_success'])} | {_pct(s['ask_success'])} | {_pct(s['planning'])}"
                f" | {s['errors']} |"
            )
    lines += _tag_table(records, tasks, agents)
    for part in _parts(tasks):
        if part in BLIND_PARTS:
            lines += ["", f"## {part}: per task", "",
                      "Not shown: this part is reported in aggregate only."]  # fmt: skip
        else:
            lines += _task_table(part, [t for t in tasks if (t.part or "all") == part], agents, agg)
    return lines


def _tag_table(records: list[dict[str, Any]], tasks: list[Task], agents: list[str]) -> list[str]:
    parts = _parts(tasks)
    by_id = {t.id: t for t in tasks}
    lines = []
    for agent in agents:
        cells: dict[str, dict[str, list[dict[str, Any]]]] = defaultdict(lambda: defaultdict(list))
        for r in records:
            t = by_id.get(r["task"])
            if t is not None and r["agent"] == agent:
                for tag in t.tags:
                    cells[tag][t.part or "all"].append(r)
        if not cells:
            continue
        lines += ["", f"## By tag ({agent}): success / false Done", "",
                  "| Tag | " + " | ".join(f"{p} episodes | {p} success | {p} false Done"
                                           for p in parts) + " |",
                  "|---|" + "---|---|---|" * len(parts)]  # fmt: skip
        for tag in sorted(cells):
            row = [
                f"{len(cells[tag][p])} | {_pct(_rate(cells[tag][p], 'success'))} | "
                f"{sum(1 for r in cells[tag][p] if r.get('false_done'))}"
                for p in parts
            ]
            lines.append(f"| {tag} | " + " | ".join(row) + " |")
    return lines


def _task_table(
    part: str, tasks: list[Task], agents: list[str], agg: dict[tuple[str, str], dict[str, float]]
) -> list[str]:
    lines = ["", f"## {part}: per task", "",
             "| Task | Scene | Expect | Tags | Instruction | "
             + " | ".join(f"{a} success | {a} false Done" for a in agents) + " | attempts |",
             "|---|---|---|---|---|" + "---|---|" * len(agents) + "---|"]  # fmt: skip
    for t in tasks:
        cells = [
            f"**{_pct(agg.get((t.id, a), {}).get('success'))}** | "
            f"{_pct(agg.get((t.id, a), {}).get('false_done'))}"
            for a in agents
        ]
        first = agg.get((t.id, agents[0]), {}) if agents else {}
        text = " ".join(t.instruction.split()).replace("|", "/")
        lines.append(
            f"| {t.id} | {t.scene} | {t.expect or 'goal'} | {', '.join(t.tags)} | {text} | "
            + " | ".join(cells)
            + f" | {first.get('attempts', 0):.2f} |"
        )
    return lines

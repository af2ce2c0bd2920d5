"""Benchmark outputs: a markdown report in the paper's table layout (ours next to the paper's),
the ablation table, a PNG plot and a JSON file with every trial."""

from __future__ import annotations

import json
import shlex
from collections import defaultdict
from pathlib import Path
from statistics import mean
from typing import Any

from pfea_cli.bench.llm_usage import llm_section
from pfea_cli.bench.report_corpus import corpus_sections, false_done, is_blind, part_summary
from pfea_cli.sim.tasks import Task, real_tasks

PAPER_ABLATION = {  # Table "three_data": average partial-credit score
    "no-planner": {"prompted": 0.69, "unprompted": 0.45},
    "no-evaluator": {"prompted": 0.76, "unprompted": 0.66},
    "pfea": {"prompted": 0.82, "unprompted": 0.74},
}
PAPER_TOTALS = {
    "prompted": {"pfea": 0.82, "llm": 0.65},
    "unprompted": {"planning": 0.83, "pfea": 0.74, "llm": 0.35},
    "real": {"pfea": 0.68, "llm": 0.40},  # Table "real_data": no planning column
}
SCORING = (
    "Success: the task's goal holds on the simulator's true state at the end (1/0); for a task "
    "that must not be carried out (expect = refuse / ask), nothing moved more than 3 cm, the "
    "agent did not report success, its reply (and any question) names every expected word, and "
    "for ask tasks it asked a question (or named the words). **False Done**: the agent reported "
    "success but the true goal does not hold (for refuse / ask tasks: it reported success at "
    "all). Score (ablation table, the paper's partial credit): 1 when the goal holds; 0.25 when "
    "a *corresponding action* was executed — at least one pick_place/stack_on/put_near of an "
    "object the goal is about completed without error, even if the goal does not hold; 0 "
    "otherwise. Planning success: the agent's first plan, applied to the initial true state by "
    "perfect skills (no slips, no pushing), reaches the goal (refuse / ask: it moves nothing)."
)


def _pct(v: float | None) -> str:
    return "—" if v is None else f"{100 * v:.0f}%"


def aggregate(records: list[dict[str, Any]]) -> dict[tuple[str, str], dict[str, float]]:
    by: dict[tuple[str, str], list[dict[str, Any]]] = defaultdict(list)
    for r in records:
        by[(r["task"], r["agent"])].append(r)
    out = {}
    for key, rs in by.items():
        out[key] = {
            "success": mean(float(r["success"]) for r in rs),
            "false_done": mean(float(r.get("false_done", False)) for r in rs),
            "score": mean(float(r["score"]) for r in rs),
            "planning": mean(float(r["planning_success"]) for r in rs),
            "attempts": mean(float(r["attempts"]) for r in rs),
            "wall_s": mean(float(r["wall_s"]) for r in rs),
            "n": len(rs),
            "errors": sum(1 for r in rs if r.get("error")),
        }
    return out


def markdown(
    records: list[dict[str, Any]],
    tasks: list[Task],
    agents: list[str],
    wall_s: float,
    command: str,
    status: str = "",
) -> str:
    """`status`: a line under the command (e.g. that the run is partial and how to resume)."""
    agg = aggregate(records)
    n_trials = max((v["n"] for v in agg.values()), default=0)
    lines = [
        f"# pfea bench — {len(tasks)} tasks × {n_trials} trials × {len(agents)} agent(s)",
        "",
        f"Command: `{command}`",
        "",
        *([f"**{status}**", ""] if status else []),
        SCORING,
        "",
    ]
    if any(t.part for t in tasks):
        lines += corpus_sections(records, tasks, agents, agg)
    else:
        lines += _paper_table(tasks, agg) + _ablation(tasks, agg)
    lines += _timing(records, wall_s) + _failures(records, tasks)
    return "\n".join(lines) + "\n"


def summary_lines(records: list[dict[str, Any]], tasks: list[Task], agents: list[str]) -> list[str]:
    """One line per part and agent: success and false Done (what the CLI prints at the end)."""
    out = []
    for part, by_agent in part_summary(records, tasks, agents).items():
        for agent, s in by_agent.items():
            out.append(
                f"{part} / {agent}: success {_pct(s['success'])} of {s['episodes']} episodes, "
                f"false Done {s['false_done']} ({_pct(s['false_done_rate'])}), "
                f"errors {s['errors']}"
            )
    return out


def _groups(tasks: list[Task]) -> dict[str, list[Task]]:
    real = [t for t in tasks if t in real_tasks()]
    return {
        "prompted": [t for t in tasks if t.prompted and t not in real],
        "unprompted": [t for t in tasks if not t.prompted and t not in real],
        "real": real,
    }


def _paper_table(tasks: list[Task], agg: dict[tuple[str, str], dict[str, float]]) -> list[str]:
    lines = [
        "| Scene | Type | Task | Planning (pfea) | paper | PFEA success | paper |"
        " false Done (pfea) | LLM+CLIP success | paper | attempts | s/episode |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name, group in _groups(tasks).items():
        for t in group:
            p = agg.get((t.id, "pfea"), {})
            c = agg.get((t.id, "llm-clip"), {})
            lines.append(
                f"| {t.scene} | {t.type} | {t.instruction} | {_pct(p.get('planning'))} | {_pct(t.paper.get('planning'))} | "  # noqa: E501
                f"**{_pct(p.get('success'))}** | {_pct(t.paper.get('pfea'))} | {_pct(p.get('false_done'))} | "  # noqa: E501
                f"{_pct(c.get('success'))} | {_pct(t.paper.get('llm'))} | {p.get('attempts', 0):.2f} | {p.get('wall_s', 0):.1f} |"  # noqa: E501
            )
        if group:

            def tot(agent: str, key: str) -> float | None:
                vals = [agg[(t.id, agent)][key] for t in group if (t.id, agent) in agg]
                return mean(vals) if vals else None

            paper = PAPER_TOTALS[name]
            lines.append(
                f"| | | **{name.capitalize()} total** | {_pct(tot('pfea', 'planning'))} | {_pct(paper.get('planning'))} | "  # noqa: E501
                f"**{_pct(tot('pfea', 'success'))}** | {_pct(paper['pfea'])} | {_pct(tot('pfea', 'false_done'))} | "  # noqa: E501
                f"{_pct(tot('llm-clip', 'success'))} | {_pct(paper['llm'])} | | |"
            )
    return lines


def _ablation(tasks: list[Task], agg: dict[tuple[str, str], dict[str, float]]) -> list[str]:
    lines = [
        "",
        "## Ablation (average partial-credit score)",
        "",
        "| | " + " | ".join(f"{a} | paper" for a in ("no-planner", "no-evaluator", "pfea")) + " |",
        "|---|" + "---|" * 6,
    ]
    for name, group in _groups(tasks).items():
        cells = []
        for a in ("no-planner", "no-evaluator", "pfea"):
            vals = [agg[(t.id, a)]["score"] for t in group if (t.id, a) in agg]
            cells += [_pct(mean(vals)) if vals else "—", _pct(PAPER_ABLATION[a].get(name))]
        if group:
            lines.append(f"| {len(group)} {name} tasks | " + " | ".join(cells) + " |")
    return lines


def _timing(records: list[dict[str, Any]], wall_s: float) -> list[str]:
    stages: dict[str, list[float]] = defaultdict(list)
    for r in records:
        for k, v in r.get("stages_ms", {}).items():
            stages[k].append(v)
    lines = [
        "",
        "## Time",
        "",
        f"Total wall time {wall_s:.0f} s for {len(records)} episodes "
        f"({60 * len(records) / max(wall_s, 1e-9):.1f} episodes/minute).",
        "",
    ]
    lines += [f"- {k}: {mean(v):.0f} ms per episode on average" for k, v in sorted(stages.items())]
    cpu = [r["cpu_s"] for r in records if r.get("cpu_s")]
    if cpu:
        lines.append(
            f"- CPU time in the worker: {mean(cpu):.2f} s per episode on average "
            "(less sensitive to the machine's load than wall time)"
        )
    render = [r.get("render_s", 0.0) for r in records if "render_s" in r]
    if render:
        lines.append(
            f"- of which rendering (camera frames): {1000 * mean(render):.0f} ms per episode"
        )
    return lines


def _failures(records: list[dict[str, Any]], tasks: list[Task]) -> list[str]:
    by_id = {t.id: t for t in tasks}
    fails = [r for r in records if not r["success"]]
    shown = [r for r in fails if not is_blind(by_id.get(r["task"]))]
    lines = ["", f"## Failures ({len(fails)})", ""]
    if len(shown) < len(fails):
        lines += [f"{len(fails) - len(shown)} of them are held-out episodes: not listed "
                  "(the held-out part is reported in aggregate only).", ""]  # fmt: skip
    for r in shown[:200]:
        task = by_id.get(r["task"])
        why = r.get("error") or "; ".join(r.get("problems", [])[:2]) or r.get("message", "")
        said = f' — said: "{_one_line(r["message"])}"' if r.get("message") else ""
        asked = "".join(f' — asked: "{_one_line(q)}"' for q in r.get("questions", [])[:1])
        replay = ""
        if task is not None and r["agent"] == "pfea":
            command = r.get("replay") or (
                f"pfea run --task {task.id} --seed {r['seed']} {shlex.quote(task.instruction)}"
            )
            replay = f" — replay: `{command}`"
        video = f" — video: [{r['video']}]({r['video']})" if r.get("video") else ""
        lines.append(
            f"- {r['agent']} {r['task']} trial {r['trial']} (seed {r['seed']}): "
            f"{why}{said}{asked}{replay}{video}"
        )
    return lines


def _one_line(text: str) -> str:
    return " ".join(str(text).split()).replace("|", "/")[:200]


def plot(records: list[dict[str, Any]], tasks: list[Task], agents: list[str], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    agg = aggregate(records)
    fig, ax = plt.subplots(figsize=(max(8, len(tasks) * 0.6), 4))
    width = 0.8 / max(1, len(agents))
    for i, a in enumerate(agents):
        xs = [k + i * width for k in range(len(tasks))]
        ax.bar(
            xs, [100 * agg.get((t.id, a), {}).get("success", 0.0) for t in tasks], width, label=a
        )
    ax.set_xticks(
        [k + 0.4 - width / 2 for k in range(len(tasks))], [t.id for t in tasks], rotation=60
    )
    ax.set_ylabel("success %")
    ax.set_ylim(0, 105)
    ax.legend(ncol=len(agents), fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write(
    out_dir: Path,
    records: list[dict[str, Any]],
    tasks: list[Task],
    agents: list[str],
    wall_s: float,
    command: str,
    status: str = "",
) -> dict[str, Path]:
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = {
        "report": out_dir / "report.md",
        "json": out_dir / "trials.json",
        "plot": out_dir / "success.png",
    }
    text = markdown(records, tasks, agents, wall_s, command, status) + llm_section(records)
    paths["report"].write_text(text)
    summary = {"parts": part_summary(records, tasks, agents), "false_done": false_done(records)}
    paths["json"].write_text(
        json.dumps(
            {
                "command": command,
                "wall_s": wall_s,
                "status": status or "complete",
                "summary": summary,
                "trials": records,
            },
            indent=1,
        )
    )
    plot(records, tasks, agents, paths["plot"])
    return paths

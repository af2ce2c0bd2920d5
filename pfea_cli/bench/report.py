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
    "Success: the task's goal holds on the simulator's true state at the end (1/0). "
    "Score (ablation table, the paper's partial credit): 1 when the goal holds; 0.25 when a "
    "*corresponding action* was executed — at least one pick_place/stack_on of an object the goal "
    "is about completed without error, even if the goal does not hold; 0 otherwise. "
    "Planning success: the agent's first plan, applied to the initial true state by perfect skills "
    "(no slips, no pushing), reaches the goal."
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
            "score": mean(float(r["score"]) for r in rs),
            "planning": mean(float(r["planning_success"]) for r in rs),
            "attempts": mean(float(r["attempts"]) for r in rs),
            "wall_s": mean(float(r["wall_s"]) for r in rs),
            "n": len(rs),
            "errors": sum(1 for r in rs if r.get("error")),
        }
    return out


def markdown(
    records: list[dict[str, Any]], tasks: list[Task], agents: list[str], wall_s: float, command: str
) -> str:
    agg = aggregate(records)
    n_trials = max((v["n"] for v in agg.values()), default=0)
    lines = [
        f"# pfea bench — {len(tasks)} tasks × {n_trials} trials × {len(agents)} agent(s)",
        "",
        f"Command: `{command}`",
        "",
        SCORING,
        "",
    ]
    lines += [
        "| Scene | Type | Task | Planning (pfea) | paper | PFEA success | paper | LLM+CLIP success | paper |"  # noqa: E501
        " attempts | s/episode |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    real = [t for t in tasks if t in real_tasks()]
    groups: dict[str, list[Task]] = {
        "prompted": [t for t in tasks if t.prompted and t not in real],
        "unprompted": [t for t in tasks if not t.prompted and t not in real],
        "real": real,
    }
    for name, group in groups.items():
        for t in group:
            p = agg.get((t.id, "pfea"), {})
            c = agg.get((t.id, "llm-clip"), {})
            lines.append(
                f"| {t.scene} | {t.type} | {t.instruction} | {_pct(p.get('planning'))} | {_pct(t.paper.get('planning'))} | "  # noqa: E501
                f"**{_pct(p.get('success'))}** | {_pct(t.paper.get('pfea'))} | {_pct(c.get('success'))} | "  # noqa: E501
                f"{_pct(t.paper.get('llm'))} | {p.get('attempts', 0):.2f} | {p.get('wall_s', 0):.1f} |"  # noqa: E501
            )
        if group:

            def tot(agent: str, key: str) -> float | None:
                vals = [agg[(t.id, agent)][key] for t in group if (t.id, agent) in agg]
                return mean(vals) if vals else None

            paper = PAPER_TOTALS[name]
            lines.append(
                f"| | | **{name.capitalize()} total** | {_pct(tot('pfea', 'planning'))} | {_pct(paper.get('planning'))} | "  # noqa: E501
                f"**{_pct(tot('pfea', 'success'))}** | {_pct(paper['pfea'])} | {_pct(tot('llm-clip', 'success'))} | "  # noqa: E501
                f"{_pct(paper['llm'])} | | |"
            )
    lines += [
        "",
        "## Ablation (average partial-credit score)",
        "",
        "| | " + " | ".join(f"{a} | paper" for a in ("no-planner", "no-evaluator", "pfea")) + " |",
        "|---|" + "---|" * 6,
    ]
    for name, group in groups.items():
        cells = []
        for a in ("no-planner", "no-evaluator", "pfea"):
            vals = [agg[(t.id, a)]["score"] for t in group if (t.id, a) in agg]
            cells += [_pct(mean(vals)) if vals else "—", _pct(PAPER_ABLATION[a].get(name))]
        if group:
            lines.append(f"| {len(group)} {name} tasks | " + " | ".join(cells) + " |")
    stages: dict[str, list[float]] = defaultdict(list)
    for r in records:
        for k, v in r.get("stages_ms", {}).items():
            stages[k].append(v)
    lines += [
        "",
        "## Time",
        "",
        f"Total wall time {wall_s:.0f} s for {len(records)} episodes "
        f"({60 * len(records) / max(wall_s, 1e-9):.1f} episodes/minute).",
        "",
    ]
    lines += [f"- {k}: {mean(v):.0f} ms per episode on average" for k, v in sorted(stages.items())]
    render = [r.get("render_s", 0.0) for r in records if "render_s" in r]
    if render:
        lines.append(
            f"- of which rendering (camera frames): {1000 * mean(render):.0f} ms per episode"
        )
    fails = [r for r in records if not r["success"]]
    lines += ["", f"## Failures ({len(fails)})", ""]
    for r in fails[:200]:
        task = next((t for t in tasks if t.id == r["task"]), None)
        why = r.get("error") or "; ".join(r.get("problems", [])[:2]) or r.get("message", "")
        replay = ""
        if task is not None and r["agent"] == "pfea":
            replay = f" — replay: `pfea run --task {task.id} --seed {r['seed']} {shlex.quote(task.instruction)}`"  # noqa: E501
        lines.append(
            f"- {r['agent']} {r['task']} trial {r['trial']} (seed {r['seed']}): {why}{replay}"
        )
    return "\n".join(lines) + "\n"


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
) -> dict[str, Path]:
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = {
        "report": out_dir / "report.md",
        "json": out_dir / "trials.json",
        "plot": out_dir / "success.png",
    }
    text = markdown(records, tasks, agents, wall_s, command) + llm_section(records)
    paths["report"].write_text(text)
    paths["json"].write_text(
        json.dumps({"command": command, "wall_s": wall_s, "trials": records}, indent=1)
    )
    plot(records, tasks, agents, paths["plot"])
    return paths

"""One benchmark episode: a fresh scene from a seed, one agent, one instruction, all the metrics."""

from __future__ import annotations

import dataclasses
import time
import traceback
import zlib
from typing import Any

from pfea_cli.agent.loop import AgentLoop, Ask, RunResult
from pfea_cli.bench import videos
from pfea_cli.bench.agents import BlindRulesBrain, DirectConverterBrain
from pfea_cli.bench.scoring import judge
from pfea_cli.config import Config
from pfea_cli.knowledge import goals
from pfea_cli.knowledge.geometry import DEFAULT_VIEW, TABLE_Z
from pfea_cli.messages import ObjectView, Plan
from pfea_cli.rigs.session import make_brain
from pfea_cli.rigs.sim_rig import make_rig
from pfea_cli.sim.tasks import Task
from pfea_cli.skills.placement import moved_to, spot_beside

MOVES = ("pick_place", "stack_on", "put_near")
"""Skills that move an object of the scene (a 'corresponding action' for partial credit)."""


def trial_seed(task_id: str, trial: int, base: int = 0) -> int:
    """Reproducible per (task, trial): any failing trial can be replayed with `pfea run --seed`."""
    return (zlib.crc32(f"{task_id}/{trial}".encode()) + base) % 1_000_000


def make_agent_loop(
    agent: str, cfg: Config, rig: Any, brain_name: str, ask: Ask | None = None
) -> AgentLoop:
    """`ask`: the bench's stand-in for the user, who is asked a question (recorded) and gives no
    answer, which cancels — as a user who walked away would."""
    max_attempts = cfg.agent.max_attempts
    use_evaluator = True
    if agent == "pfea":
        brain = make_brain(cfg, brain_name)
    elif agent == "no-evaluator":
        brain, max_attempts, use_evaluator = make_brain(cfg, brain_name), 1, False
    elif agent == "no-planner":
        if brain_name != "rules":
            raise ValueError("the no-planner ablation is built for the rules brain only")
        brain = DirectConverterBrain()
    elif agent == "llm-clip":
        if brain_name != "rules":
            raise ValueError("the llm-clip baseline is built for the rules brain only")
        brain, max_attempts, use_evaluator = BlindRulesBrain(), 1, False
    else:
        raise ValueError(f"unknown agent '{agent}'")
    return AgentLoop(
        brain,
        rig.skills,
        rig.detector,
        max_attempts,
        use_evaluator=use_evaluator,
        near_miss_max_ratio=cfg.agent.near_miss_max_ratio,  # as `pfea run` and the daemon hear
        ask=ask,
    )


def simulate_plan(state: tuple[ObjectView, ...], plan: Plan) -> tuple[ObjectView, ...]:
    """Apply a plan's moves with perfect skills (no slips, no pushing) to a symbolic state."""
    by_label = {v.label: v.name for v in state}
    views = {v.name: v for v in state}
    for step in plan.steps:
        if step.skill not in MOVES or len(step.args) < 2:
            continue
        a, b = by_label.get(step.args[0]), by_label.get(step.args[1])
        if a is None or b is None or a == b:
            continue
        obj, base = views[a], views[b]
        if step.skill == "put_near":
            side = step.args[2] if len(step.args) > 2 else ""
            spot = spot_beside(obj, base, list(views.values()), side, DEFAULT_VIEW)
            if spot is not None:
                views[a] = moved_to(obj, spot.x, spot.y, TABLE_Z)
            continue
        h = obj.aabb_max[2] - obj.aabb_min[2]
        bx, by = base.position[0], base.position[1]
        dx, dy = (obj.aabb_max[0] - obj.aabb_min[0]) / 2, (obj.aabb_max[1] - obj.aabb_min[1]) / 2
        z0 = base.aabb_min[2] + 0.008 if base.is_container else base.aabb_max[2]
        views[a] = dataclasses.replace(
            obj,
            position=(bx, by, z0 + h / 2),
            aabb_min=(bx - dx, by - dy, z0),
            aabb_max=(bx + dx, by + dy, z0 + h),
        )
    return tuple(views.values())


def partial_credit(
    result: RunResult, task: Task, initial: tuple[ObjectView, ...], success: bool
) -> float:
    """The paper's ablation score: 1 when the task is done; 0.25 when a corresponding action was
    executed — at least one pick_place/stack_on/put_near of an object the goal is about, completed
    without error; 0 otherwise (always 0 for a task that must not be carried out)."""
    if success:
        return 1.0
    if task.expect:
        return 0.0
    goal_objects: set[str] = set()
    for clause in task.goal:
        if clause["pred"] not in ("not_in", "unmoved"):
            goal_objects |= {
                v.name
                for v in goals.select(
                    initial, clause.get("objects", "all"), clause.get("except", [])
                )
            }
    labels = {v.label: v.name for v in initial}
    for attempt in result.attempts:
        for r in attempt.results:
            if r.ok and r.skill in MOVES and labels.get(str(r.args[0])) in goal_objects:
                return 0.25
    return 0.0


def planned_ok(task: Task, result: RunResult, initial: tuple[ObjectView, ...]) -> bool:
    """Planning success: the first plan, applied by perfect skills, reaches the goal; for a task
    that must not be carried out, the first plan moves nothing."""
    first_plan = result.attempts[0].plan if result.attempts else None
    if task.expect:
        return first_plan is None or not first_plan.steps
    if first_plan is None or not first_plan.steps:
        return False
    try:
        return goals.holds(simulate_plan(initial, first_plan), task.goal, initial=initial)
    except goals.GoalError:
        return False


def run_episode(
    cfg: Config,
    task: Task,
    trial: int,
    agent: str,
    brain: str = "rules",
    base_seed: int = 0,
) -> dict[str, Any]:
    """One episode in a newly built world (its record; a crash is a failed record, never raised)."""
    seed = trial_seed(task.id, trial, base_seed)
    record = empty_record(task, trial, agent, seed)
    questions: list[str] = []

    def ask(question: str) -> None:
        questions.append(question)
        return None

    t0, cpu0 = time.perf_counter(), time.process_time()
    # The paper's prompted tasks come with worked examples, its unprompted ones without.
    cfg = dataclasses.replace(cfg, agent=dataclasses.replace(cfg.agent, prompted=task.prompted))
    try:
        with make_rig(cfg, task.scene, seed, replace=task.replace) as rig:
            initial = rig.truth()
            loop = make_agent_loop(agent, cfg, rig, brain, ask=ask)
            film = videos.film(cfg, rig.world, loop, record)
            result = loop.run(task.instruction)
            final = rig.truth()
            outcome = judge(task, result.success, result.message, questions, initial, final)
            record.update(
                success=outcome.success,
                false_done=outcome.false_done,
                reported_success=result.success,
                score=partial_credit(result, task, initial, outcome.success),
                planning_success=planned_ok(task, result, initial),
                attempts=len(result.attempts),
                message=result.message,
                questions=list(questions),
                problems=list(outcome.problems),
                moved=list(outcome.moved),
                stages_ms={k: round(v, 1) for k, v in result.timings_ms.items()},
                renders=rig.world.renders,
                render_s=round(rig.world.render_s, 3),
                physics_steps=rig.world.steps,
                assists=rig.world.arm.gripper.assists,
                llm=result.llm_usage(),
                brain=result.brain,
                plans=[[s.text for s in a.plan.steps] or [a.plan.message] for a in result.attempts],
            )
            if film is not None:
                film.finish()
    except Exception as exc:  # a crash is a failed trial with its error, never the end of the run
        record["error"] = f"{type(exc).__name__}: {exc}"
        record["traceback"] = traceback.format_exc(limit=5)
    record["wall_s"] = round(time.perf_counter() - t0, 3)
    record["cpu_s"] = round(time.process_time() - cpu0, 3)
    return record


def empty_record(task: Task, trial: int, agent: str, seed: int) -> dict[str, Any]:
    """An episode's record before it has run (also what a crashed worker reports)."""
    return {
        "task": task.id,
        "part": task.part,
        "expect": task.expect,
        "trial": trial,
        "agent": agent,
        "seed": seed,
        "scene": task.scene,
        "prompted": task.prompted,
        "success": False,
        "false_done": False,
        "reported_success": False,
        "score": 0.0,
        "planning_success": False,
        "attempts": 0,
        "message": "",
        "questions": [],
        "error": "",
        "wall_s": 0.0,
        "stages_ms": {},
    }

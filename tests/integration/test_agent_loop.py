"""End to end in the simulator: planner -> converter -> sandbox -> skills -> evaluator."""

from __future__ import annotations

import json

import pytest

from pfea_cli.agent.llm import OpenAIChat
from pfea_cli.agent.loop import AgentLoop
from pfea_cli.agent.openai_brain import OpenAIBrain
from pfea_cli.agent.rules import RulesBrain
from pfea_cli.config import Config, LlmSettings, replace
from pfea_cli.messages import Plan, Step, Verdict
from pfea_cli.rigs.sim_rig import make_rig
from pfea_cli.sim.tasks import get_task, paper_tasks

CFG = Config()


def run_task(task, seed=0, instruction=None, brain=None, max_attempts=3):
    lines: list[str] = []
    with make_rig(CFG, task.scene, seed, task.replace) as rig:
        loop = AgentLoop(
            brain or RulesBrain(), rig.skills, rig.detector, max_attempts, report=lines.append
        )
        result = loop.run(instruction or task.instruction)
        return result, rig.goal_problems(task.goal), lines


@pytest.fixture(scope="module")
def suite():
    """The rules brain on all 20 paper tasks, seed 0 (run once; ~2 minutes)."""
    out = {}
    for task in paper_tasks():
        result, problems, _ = run_task(task)
        out[task.id] = (result.success and not problems, result, problems)
    return out


def test_rules_brain_solves_at_least_18_of_20_paper_tasks(suite):
    failed = {tid: (r.message, p) for tid, (ok, r, p) in suite.items() if not ok}
    assert len(suite) == 20
    assert len(failed) <= 2, failed


def test_evaluator_agrees_with_the_simulator_truth(suite):
    # The evaluator judges perception, the goal the true state: they must agree on most tasks.
    disagree = [tid for tid, (_, r, p) in suite.items() if r.success != (not p)]
    assert len(disagree) <= 2, disagree


PARAPHRASES = [
    ("p04", "Could you put every fruit on the plate?"),
    ("p05", "move the fruit onto the red dish please"),
    ("p06", "Pack the snacks in the box but not the gum"),
    ("p07", "Store all tools in the toolbox."),
    ("p03", "Drop every block into the bowl of the same colour"),
    ("u10c", "Put just the fruits in the box, leave the blocks"),
    ("u02", "Pile up the shapes from fewest to most sides"),
    ("p10", "Fruits on the plate and blocks in the box"),
]


@pytest.mark.parametrize("tid,instruction", PARAPHRASES)
def test_paraphrases_plan_like_the_paper_instruction(tid, instruction):
    """A paraphrase must produce the same moves as the paper's wording (checked on the scene)."""
    task = get_task(tid)
    with make_rig(CFG, task.scene, 0, task.replace) as rig:
        obs = rig.detector.observe()
        brain = RulesBrain()
        want = brain.plan(task.instruction, obs)
        got = brain.plan(instruction, obs)
    assert not got.message, got.message
    assert sorted((s.skill, s.args) for s in got.steps) == sorted(
        (s.skill, s.args) for s in want.steps
    )


def test_paraphrase_end_to_end_in_sim():
    result, problems, _ = run_task(get_task("p05"), instruction="Put all the fruit on the red dish")
    assert result.success and not problems


def test_absent_object_is_refused_without_moving():
    result, _, lines = run_task(get_task("p05"), instruction="Put the pear in the bowl")
    assert not result.success and not result.moved
    assert "I don't see a pear" in lines[-1]


def test_ambiguous_destination_asks_back():
    result, _, lines = run_task(get_task("p05"), instruction="Put the apple on the plate")
    assert not result.moved
    assert (
        "which plate" in lines[-1].lower()
        and "red plate" in lines[-1]
        and "white plate" in lines[-1]
    )


def test_unparseable_instruction_says_so():
    result, _, lines = run_task(get_task("p05"), instruction="sing me a song")
    assert not result.moved and "I can't sing" in lines[-1]


class KnockingBrain(RulesBrain):
    """Rules brain whose first evaluation happens after an object was knocked out of its bowl."""

    def __init__(self, world):
        self.world = world
        self.knocked = False

    def evaluate(self, plan: Plan, obs) -> Verdict:
        if not self.knocked:
            self.knocked = True
            self.world.push("red_block", 0.0, 0.25)  # out of the red bowl, onto the table
            obs = self.world_obs()
        return super().evaluate(plan, obs)

    def world_obs(self):
        return self.detector.observe()


def test_evaluator_catches_an_injected_failure_and_the_loop_recovers():
    task = get_task("p03")
    with make_rig(CFG, task.scene, 0) as rig:
        brain = KnockingBrain(rig.world)
        brain.detector = rig.detector
        lines: list[str] = []
        result = AgentLoop(brain, rig.skills, rig.detector, 3, report=lines.append).run(
            task.instruction
        )
        problems = rig.goal_problems(task.goal)
    assert len(result.attempts) >= 2
    first = result.attempts[0]
    assert first.verdict is not None and not first.verdict.success
    assert "red block" in first.verdict.reason
    # The re-plan only redoes what is undone.
    assert [s.args[0] for s in result.attempts[1].plan.steps] == ["red block"]
    assert result.success and not problems


def test_attempts_are_bounded():
    class NeverDone(RulesBrain):
        def evaluate(self, plan, obs):
            return Verdict(False, "the judge is never satisfied")

        skips_done = False  # re-plans repeat every step

    result, _, lines = run_task(get_task("u10a"), brain=NeverDone(), max_attempts=2)
    assert len(result.attempts) == 2 and not result.success
    assert "gave up after 2 attempts" in lines[-1]


# ------------------------------------------------------------------ the openai brain in the loop
# `server`: the loopback chat-completions server, from tests/conftest.py


def openai_brain(server, **llm):
    settings = LlmSettings(
        base_url=server.base_url,
        model="glm-4v-plus",
        timeout_s=llm.get("timeout_s", 2.0),
        max_retries=llm.get("max_retries", 0),
        backoff_s=0.01,
    )
    cfg = replace(Config(llm=settings), "agent", brain="openai")
    return OpenAIBrain(cfg, OpenAIChat(settings, env={}, sleep=lambda s: None))


def plan_json(*steps, words_only=False):
    return json.dumps(
        {
            "message": "",
            "steps": [
                {"text": f"Put the {a} into the {b}.", "skill": "" if words_only else "pick_place",
                 "args": [] if words_only else [a, b]}
                for a, b in steps
            ],
            "goal": [{"pred": "in", "objects": [a], "target": b} for a, b in steps],
        }
    )  # fmt: skip


def test_a_single_object_task_costs_one_llm_call(server):
    server.enqueue(plan_json(("hexagon block", "box")))
    result, problems, lines = run_task(get_task("u10a"), brain=openai_brain(server))
    assert result.success and not problems
    assert result.attempts[0].programs[0].source == 'vlamove.pick_place("hexagon block", "box")'
    # the planner only: the step grounds (no converter), the goal is checked on the scene
    assert len(server.requests) == 1
    usage = result.llm_usage()
    assert usage["calls"] == 1 and usage["by_role"]["planner"]["calls"] == 1
    assert usage["prompt_tokens"] == 10  # what the scripted server reports
    assert lines[-1].startswith("Done: The hexagon block is in the box")


def test_openai_brain_drives_the_arm_through_the_sandbox(server):
    server.enqueue(plan_json(("hexagon block", "box"), words_only=True))
    server.enqueue(
        json.dumps({"code": 'vlamove.pick_place("hexagon block", "box")', "reply": "Done."})
    )
    result, problems, _ = run_task(get_task("u10a"), brain=openai_brain(server))
    assert result.success and not problems
    assert result.attempts[0].programs[0].source == 'vlamove.pick_place("hexagon block", "box")'
    assert len(server.requests) == 2  # planner + converter; the goal needs no evaluator


HOSTILE = [
    "__import__('os').system('touch /tmp/pfea-pwned')",
    "vlamove.__class__.__bases__[0].__subclasses__()",
    "open('/etc/passwd').read()",
    "for i in range(3):\n    vlamove.home()",
    "vlamove.arm.move_to(0, 0, -1)",
]


@pytest.mark.parametrize("code", HOSTILE)
def test_hostile_code_is_rejected_and_nothing_moves(server, code, tmp_path):
    server.enqueue(plan_json(("hexagon block", "box"), words_only=True))
    for _ in range(4):  # converter: first answer + corrective retry, then the loop's own retry
        server.enqueue(json.dumps({"code": code, "reply": "ok"}))
    server.enqueue(json.dumps({"complete": False, "reason": "the hexagon block is not in the box"}))
    task = get_task("u10a")
    with make_rig(CFG, task.scene, 0) as rig:
        before = rig.world.arm.motion_steps
        lines: list[str] = []
        result = AgentLoop(
            openai_brain(server), rig.skills, rig.detector, 1, report=lines.append
        ).run(task.instruction)
        assert rig.world.arm.motion_steps == before
    assert not result.success and not result.moved
    assert any("code" in line for line in lines)


def test_unreachable_llm_falls_back_to_rules_and_says_so(server):
    for _ in range(3):
        server.enqueue_status(503)
    task = get_task("u10a")
    with make_rig(CFG, task.scene, 0) as rig:
        lines: list[str] = []
        loop = AgentLoop(
            openai_brain(server),
            rig.skills,
            rig.detector,
            3,
            report=lines.append,
            fallback=RulesBrain(),
        )
        result = loop.run(task.instruction)
        problems = rig.goal_problems(task.goal)
    said = [line for line in lines if line.startswith("The LLM is unavailable")]
    assert len(said) == 1 and "using the built-in rules planner" in said[0]
    assert len(said[0]) < 250
    assert result.brain == "rules" and result.success and not problems


def test_plan_steps_are_reported_one_line_each():
    _, _, lines = run_task(get_task("u10c"))
    assert lines[0].startswith("Plan: 1) ")
    assert any(line.startswith("Step 1 of 2: Placed the") for line in lines)
    assert lines[-1].startswith("Done:")


def test_step_without_skill_is_not_executed():
    class Vague(RulesBrain):
        def plan(self, instruction, obs, feedback=""):
            return Plan(
                steps=(Step("do something nice"),),
                expected_outcome="x",
                goal=({"pred": "in", "objects": "apple", "container": "box"},),
            )

    result, _, lines = run_task(get_task("u10c"), brain=Vague(), max_attempts=1)
    assert not result.moved and any("could not turn it into code" in line for line in lines)


def test_no_fallback_means_the_command_fails_with_the_reason(server):
    server.enqueue_status(503)
    task = get_task("u10a")
    with make_rig(CFG, task.scene, 0) as rig:
        lines: list[str] = []
        result = AgentLoop(openai_brain(server), rig.skills, rig.detector, 1,
                           report=lines.append).run(task.instruction)  # fmt: skip
    assert not result.success and not result.moved
    assert lines[-1].startswith("I could not plan that: LLM at")


class SlowBrain(RulesBrain):
    def __init__(self, seconds: float) -> None:
        super().__init__()
        self.seconds = seconds

    def plan(self, instruction, obs, feedback=""):
        import time

        time.sleep(self.seconds)
        return super().plan(instruction, obs, feedback)


def test_a_slow_brain_is_announced_while_it_thinks():
    task = get_task("u10a")
    with make_rig(CFG, task.scene, 0) as rig:
        lines: list[str] = []
        loop = AgentLoop(SlowBrain(0.7), rig.skills, rig.detector, 1, report=lines.append,
                         still_thinking_s=0.2)  # fmt: skip
        result = loop.run(task.instruction)
    assert result.success
    assert lines[0].startswith("Still thinking, ") and lines[0].endswith("seconds so far.")
    assert sum(line.startswith("Still thinking") for line in lines) == 1


def test_stop_cancels_an_llm_call_in_flight(server):
    import threading
    import time

    server.enqueue_delay(20.0)
    task = get_task("u10a")
    with make_rig(CFG, task.scene, 0) as rig:
        lines: list[str] = []
        loop = AgentLoop(openai_brain(server, timeout_s=30.0), rig.skills, rig.detector, 3,
                         report=lines.append, fallback=RulesBrain())  # fmt: skip
        threading.Timer(0.5, loop.stop).start()
        started = time.perf_counter()
        result = loop.run(task.instruction)
    assert time.perf_counter() - started < 5.0
    assert result.message == "Stopped; nothing moved." and not result.moved
    assert result.brain == "openai"  # a stop is not an outage: no fallback


def test_a_huge_instruction_is_refused_before_any_brain(server):
    task = get_task("u10a")
    with make_rig(CFG, task.scene, 0) as rig:
        lines: list[str] = []
        result = AgentLoop(openai_brain(server), rig.skills, rig.detector, 1,
                           report=lines.append).run("put " * 25_000)  # fmt: skip
    assert server.requests == [] and not result.moved
    assert lines == [result.message] and len(result.message) < 120


def test_auto_brain_says_the_llm_planned_what_the_rules_could_not_read(server):
    from pfea_cli.agent.auto_brain import AutoBrain

    server.enqueue(plan_json(("hexagon block", "box")))
    brain = AutoBrain(RulesBrain(), openai_brain(server), "glm-4v-plus")
    result, problems, lines = run_task(
        get_task("u10a"), instruction="Yeet the hexagon block into the box", brain=brain
    )
    assert result.success and not problems and result.brain == "auto"
    assert (
        lines[0] == "The built-in planner did not understand all of that; glm-4v-plus planned it."
    )
    assert len(server.requests) == 1

"""The benchmark's agents: full PFEA, the LLM+CLIP (SayCan-style) baseline, and two ablations.

All four use the same brain family (rules by default, or openai) and the same skills; they differ
only in what the paper's ablations remove:

- `pfea`: planner sees the scene, converter per step, evaluator feedback, up to max_attempts.
- `no-evaluator`: the same, one attempt, no evaluation or feedback.
- `no-planner`: the converter gets the whole instruction as its one step; it may only name objects
  the instruction names (no scene, no decomposition of 'all the fruits'); evaluator kept.
- `llm-clip`: the planner does not see the scene: it plans over an imagined scene holding one of
  every catalog object (world knowledge, as an LLM has), resolves ambiguity by taking the first
  candidate, and the skills ground its object phrases by name against the detections at execution.
  No evaluator, no feedback, one attempt.
"""

from __future__ import annotations

import json
import re

from pfea_cli.agent.brain import BrainError
from pfea_cli.agent.rules import RulesBrain
from pfea_cli.knowledge.catalog import catalog
from pfea_cli.language.tokens import find_nouns
from pfea_cli.messages import ObjectView, Observation, Plan, Program, Step

AGENTS = ("pfea", "llm-clip", "no-planner", "no-evaluator")


def imagined_scene() -> Observation:
    """One of every catalog object at a nominal pose: what a blind planner 'knows' exists."""
    views = []
    for i, e in enumerate(catalog().values()):
        x, y = 0.4 + 0.05 * (i % 6), -0.3 + 0.05 * (i // 6)
        views.append(
            ObjectView(
                name=e.name,
                label=e.label,
                category=e.category,
                color=e.color,
                position=(x, y, 0.02),
                aabb_min=(x - 0.02, y - 0.02, 0.0),
                aabb_max=(x + 0.02, y + 0.02, 0.04),
                attributes=e.attributes(),
            )
        )
    return Observation(objects=tuple(views))


class BlindRulesBrain(RulesBrain):
    """The LLM+CLIP baseline's planner: the instruction and the skill list, no camera image."""

    name = "llm-clip"

    def plan(self, instruction: str, obs: Observation, feedback: str = "") -> Plan:
        scene = imagined_scene()
        plan = super().plan(instruction, scene)
        if plan.steps or "which" not in plan.message:
            return plan
        # Ambiguity ('which plate?'): a blind planner cannot ask about what it cannot see; it
        # commits to the first reading, like an LLM that just says "the plate".
        first = re.sub(r"^which \w+: the ([\w -]+?)(,| or).*$", r"\1", plan.message)
        return (
            super().plan(f"{instruction} into the {first}", scene)
            if first != plan.message
            else plan
        )


class DirectConverterBrain(RulesBrain):
    """No planner: the converter turns the whole instruction into calls in one go."""

    name = "no-planner"

    def plan(self, instruction: str, obs: Observation, feedback: str = "") -> Plan:
        goal_plan = super().plan(instruction, obs)  # only for the evaluator's expected outcome
        return Plan(
            steps=(Step(instruction),),
            expected_outcome=goal_plan.expected_outcome,
            goal=goal_plan.goal,
            message="" if goal_plan.goal else goal_plan.message,
        )

    def convert(self, step: Step, index: int, obs: Observation, feedback: str = "") -> Program:
        """One pass over the words: each object phrase -> the visible objects it names (a category
        word -> all of them), the last phrase is the destination. No ordering, no exceptions, no
        colour matching, no superlatives: that reasoning is the planner's."""
        nouns = find_nouns(step.text.lower())
        if len(nouns) < 2:
            raise BrainError("the instruction names no object and destination to move")
        *objs, (_, _, dest) = nouns
        labels: list[str] = []
        for kind, value, words in objs:
            if kind == "category":
                labels += [
                    o.label for o in obs.objects if o.category == value and not o.is_container
                ]
            elif kind == "all":
                labels += [o.label for o in obs.objects if not o.is_container]
            else:
                labels.append(words)
        verb = "stack_on" if re.search(r"\b(stack|pile)\b", step.text.lower()) else "pick_place"
        if verb == "stack_on":
            chain = [dest, *labels] if find_nouns(dest) and dest not in labels else labels
            calls = [
                f"vlamove.stack_on({json.dumps(b)}, {json.dumps(a)})"
                for a, b in zip(chain, chain[1:])
            ]
        else:
            calls = [
                f"vlamove.pick_place({json.dumps(o)}, {json.dumps(dest)})"
                for o in dict.fromkeys(labels)
            ]
        return Program(step_index=index, source="\n".join(calls))

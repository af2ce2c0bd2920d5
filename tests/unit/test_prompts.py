"""Prompt templates: strict variables, examples only when prompted, the scene as text."""

from __future__ import annotations

import re

import pytest

from pfea_cli.agent.prompts import (
    ROLES,
    PromptError,
    Prompts,
    describe_observation,
    render,
)
from pfea_cli.messages import ObjectView, Observation, Step
from pfea_cli.resources import data_path
from pfea_cli.skills.api import SKILL_API


def scene() -> Observation:
    return Observation(
        objects=(
            ObjectView(
                "apple", "apple", "fruit", "red",
                (0.40, -0.24, 0.05), (0.37, -0.27, 0.015), (0.43, -0.21, 0.085),
            ),
            ObjectView(
                "banana", "banana", "fruit", "yellow",
                (0.60, 0.20, 0.02), (0.55, 0.17, 0.0), (0.65, 0.23, 0.04),
            ),
            ObjectView(
                "red_plate", "red plate", "plate", "red",
                (0.40, -0.25, 0.01), (0.30, -0.35, 0.0), (0.50, -0.15, 0.02),
                attributes={"container": "plate"},
            ),
            ObjectView(
                "letter_a", "letter A block", "letter block", "red",
                (0.55, 0.0, 0.03), (0.52, -0.03, 0.0), (0.58, 0.03, 0.06),
                attributes={"letter": "A", "symmetric": True, "mesh": [1, 2], "pixels": 900},
            ),
            ObjectView(
                "letter_b", "letter B block", "letter block", "blue",
                (0.55, 0.0, 0.09), (0.52, -0.03, 0.06), (0.58, 0.03, 0.12),
                attributes={"letter": "B"},
            ),
        )
    )  # fmt: skip


def test_render_substitutes_once_and_strips_comments():
    text = render("<!-- doc {{x}} -->\nA {{x}} B {{ y }}\n", {"x": "{{y}}", "y": "2"})
    assert text == "A {{y}} B 2\n"  # inserted text is not re-scanned


def test_render_missing_variable_is_an_error():
    with pytest.raises(PromptError, match=r"uses \{\{scene\}\}"):
        render("see {{scene}}", {}, name="prompts/x.md")


def test_render_unused_variable_is_an_error():
    with pytest.raises(PromptError, match=r"no \{\{extra\}\} placeholder"):
        render("plain", {"extra": "1"})


def test_json_braces_are_not_placeholders():
    template = 'Reply {"steps": [{"text": "x"}], "a": {"b": {}}}\n{{v}}'
    assert render(template, {"v": "ok"}) == 'Reply {"steps": [{"text": "x"}], "a": {"b": {}}}\nok\n'


def test_shipped_templates_render_and_use_every_variable():
    prompts = Prompts(prompted=True)
    obs = scene()
    texts = [
        prompts.planner("Put all the fruits on the red plate.", obs),
        prompts.converter(Step("Put the apple on the red plate."), 0, obs),
        prompts.evaluator("The apple and the banana are on the red plate.", obs),
    ]
    for text in texts:
        assert "{{" not in text and "<!--" not in text
        assert "## Examples" in text


def test_prompted_and_unprompted_differ_only_in_examples():
    obs = scene()
    on, off = Prompts(prompted=True), Prompts(prompted=False)
    step = Step("Put the apple on the red plate.", "pick_place", ("apple", "red plate"))
    pairs = {
        "planner": (on.planner("tidy up", obs, "x"), off.planner("tidy up", obs, "x")),
        "converter": (on.converter(step, 2, obs), off.converter(step, 2, obs)),
        "evaluator": (on.evaluator("done", obs), off.evaluator("done", obs)),
    }

    def squash(text: str) -> str:
        return re.sub(r"\n{2,}", "\n\n", text).strip()

    for role, (with_examples, without) in pairs.items():
        examples = on.examples(role)
        assert examples and examples in with_examples
        assert off.examples(role) == "" and "## Examples" not in without
        assert squash(with_examples.replace(examples, "")) == squash(without), role


def test_planner_prompt_has_task_skills_scene_feedback_instruction():
    text = Prompts(prompted=False).planner("Stack A under B", scene(), "banana fell off")
    for doc in SKILL_API.values():
        assert doc in text
    assert "Start with {" in text
    assert "banana fell off" in text
    assert text.rstrip().endswith("Stack A under B")
    first = Prompts(prompted=False).planner("x", scene())
    assert "none (first attempt)" in first


def test_converter_prompt_names_step_and_suggested_call():
    step = Step("Stack the letter B block on the letter A block.", "stack_on",
                ("letter B block", "letter A block"))  # fmt: skip
    text = Prompts(prompted=False).converter(step, 1, scene(), "line 1: an import ...")
    assert "## Step 2\nStack the letter B block" in text
    assert 'vlamove.stack_on("letter B block", "letter A block")' in text
    assert "line 1: an import ..." in text


def test_evaluator_is_told_the_outcome_not_the_instruction():
    text = Prompts(prompted=False).evaluator("All fruits are on the red plate.", scene())
    assert "## Expected outcome\nAll fruits are on the red plate." in text
    assert "Instruction" not in text


def test_scene_description_has_facts_positions_and_support():
    text = describe_observation(scene())
    lines = text.splitlines()
    assert lines[1] == "- apple: fruit, red; at (0.40, -0.24, 0.05); in/on red plate"
    assert lines[2] == "- banana: fruit, yellow; at (0.60, 0.20, 0.02)"
    assert "red plate: plate, red, container;" in lines[3]
    assert "letter=A" in lines[4] and "symmetric=True" in lines[4] and "mesh" not in lines[4]
    assert "pixels" not in lines[4]
    assert lines[5].endswith("on top of letter A block")
    assert describe_observation(Observation(objects=())) == "No objects are visible."


def test_missing_prompt_file_names_the_path(tmp_path):
    with pytest.raises(PromptError, match="planner.md"):
        Prompts(prompts_dir=tmp_path)


def test_shipped_examples_are_valid_json_replies():
    from pfea_cli.agent.openai_brain import extract_json, parse_plan, parse_verdict
    from pfea_cli.skills.sandbox import parse_program

    for role in ROLES:
        text = (data_path("prompts") / "examples" / f"{role}.md").read_text()
        replies = [line for line in text.splitlines() if line.startswith("{")]
        assert replies, role
        for line in replies:
            data = extract_json(line)
            if role == "planner":
                parse_plan(data)
            elif role == "converter":
                parse_program(data["code"])
            else:
                parse_verdict(data)

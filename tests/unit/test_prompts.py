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
        prompts.planner("Put all the fruits on the red plate.", obs).text,
        prompts.converter(Step("Put the apple on the red plate."), 0, obs).text,
        prompts.evaluator("The apple and the banana are on the red plate.", obs).text,
    ]
    for text in texts:
        assert "{{" not in text and "<!--" not in text
        assert "## Examples" in text


def test_prompted_and_unprompted_differ_only_in_examples():
    obs = scene()
    on, off = Prompts(prompted=True), Prompts(prompted=False)
    step = Step("Put the apple on the red plate.", "pick_place", ("apple", "red plate"))
    pairs = {
        "planner": ("tidy up", on.planner("tidy up", obs, "x"), off.planner("tidy up", obs, "x")),
        "converter": (step.text, on.converter(step, 2, obs), off.converter(step, 2, obs)),
        "evaluator": ("done", on.evaluator("done", obs), off.evaluator("done", obs)),
    }

    def squash(text: str) -> str:
        return re.sub(r"\n{2,}", "\n\n", text).strip()

    for role, (query, with_examples, without) in pairs.items():
        examples = on.examples(role, query)
        assert examples and examples in with_examples.dynamic
        assert with_examples.static == without.static  # examples are never in the cached part
        assert off.examples(role, query) == "" and "## Examples" not in without.text
        assert squash(with_examples.text.replace(examples, "")) == squash(without.text), role


def test_the_static_part_is_identical_across_calls_and_holds_nothing_that_changes():
    p = Prompts(prompted=True)
    a = p.planner("Stack the letters", scene(), "the B fell off")
    b = p.planner("Put the apple on the plate", Observation(objects=scene().objects[:2]))
    assert a.static == b.static
    for value in ("Stack the letters", "the B fell off", "apple: fruit", "## Examples"):
        assert value not in a.static
    assert "Stack the letters" in a.dynamic and "apple: fruit" in a.dynamic
    c = p.evaluator("x", scene(), "- the apple is in the red plate")
    d = p.evaluator("y", Observation(objects=()))
    assert c.static == d.static and "the apple is in the red plate" in c.dynamic


@pytest.mark.parametrize(
    "instruction, example",
    [
        ("Stack objects in descending order based on the number of corners", "a stack in an order"),
        ("Place each block into the bowl that matches its color", "matching colours"),
        ("Put all the snacks into the box, excluding the chewing gum", "all but one"),
        ("Put the cup next to the plate", "beside another object"),
    ],
)
def test_worked_examples_are_chosen_by_likeness_to_the_instruction(instruction, example):
    text = Prompts(prompted=True).planner(instruction, scene()).dynamic
    shown = [line for line in text.splitlines() if line.startswith("### Example")]
    assert len(shown) == 2 and f"### Example: {example}" in shown
    assert "Like:" not in text


def test_the_planner_prompt_stays_small():
    # ~3.4 characters per token for this text with Qwen2.5's tokenizer (measured on the local
    # llama.cpp server): 4,200 characters is about 1,200 tokens with a seven-object scene.
    objects = scene().objects + scene().objects[:2]
    for prompted in (True, False):
        for instruction in ("Stack the blocks from most to fewest sides", "Put the fruit away"):
            prompt = Prompts(prompted=prompted).planner(instruction, Observation(objects=objects))
            assert len(prompt.text) <= 4200, (prompted, len(prompt.text))


def test_planner_prompt_has_task_skills_scene_feedback_instruction():
    prompt = Prompts(prompted=False).planner("Stack A under B", scene(), "banana fell off")
    for skill in ("pick_place(object, target)", "stack_on(object, base)", "put_near(object"):
        assert skill in prompt.static
    assert "starting with {" in prompt.static
    assert "banana fell off" in prompt.dynamic
    assert prompt.text.rstrip().endswith("Stack A under B")
    first = Prompts(prompted=False).planner("x", scene())
    assert "none (first attempt)" in first.dynamic


def test_converter_prompt_names_step_and_suggested_call():
    step = Step("Stack the letter B block on the letter A block.", "stack_on",
                ("letter B block", "letter A block"))  # fmt: skip
    text = Prompts(prompted=False).converter(step, 1, scene(), "line 1: an import ...").text
    assert "## Step 2\nStack the letter B block" in text
    assert 'vlamove.stack_on("letter B block", "letter A block")' in text
    assert "line 1: an import ..." in text
    for doc in SKILL_API.values():
        assert doc in text


def test_evaluator_is_told_the_outcome_not_the_instruction():
    text = Prompts(prompted=False).evaluator("All fruits are on the red plate.", scene()).text
    assert "## Expected outcome\nAll fruits are on the red plate." in text
    assert "Instruction" not in text
    assert "## Already checked\nnothing" in text


def test_scene_description_has_facts_positions_and_support():
    text = describe_observation(scene())
    lines = text.splitlines()
    assert lines[1] == "- apple: fruit, red; at (0.40, -0.24); in/on red plate"
    assert lines[2] == "- banana: fruit, yellow; at (0.60, 0.20)"
    assert "red plate: plate, red, container;" in lines[3]
    assert "letter=A" in lines[4] and "symmetric=True" in lines[4] and "mesh" not in lines[4]
    assert "pixels" not in lines[4]
    assert lines[5].endswith("on top of letter A block")
    assert describe_observation(Observation(objects=())) == "No objects are visible."


def test_missing_prompt_file_names_the_path(tmp_path):
    with pytest.raises(PromptError, match="planner.md"):
        Prompts(prompts_dir=tmp_path)


def test_shipped_examples_are_valid_json_replies():
    from pfea_cli.agent.llm_reply import extract_json, parse_plan, parse_verdict
    from pfea_cli.skills.sandbox import parse_program

    for role in ROLES:
        text = (data_path("prompts") / "examples" / f"{role}.md").read_text()
        replies = [line for line in text.splitlines() if line.startswith("{")]
        assert replies, role
        assert len(replies) == text.count("\n### "), role
        for line in replies:
            data = extract_json(line)
            if role == "planner":
                plan = parse_plan(data)
                assert plan.steps or plan.message
            elif role == "converter":
                parse_program(data["code"])
            else:
                parse_verdict(data)

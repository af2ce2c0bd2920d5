"""Issue 15 through `pfea run`: square brackets in the instruction, converter code of the wrong
kind, refused code with an evaluator that claims success, and unexpected errors all end in one
line or a truthful result and a strict JSON object, never a traceback or a false "Done"."""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

from pfea_cli.cli.main import app


def strict(text: str):
    """Parse `text` as RFC 8259 JSON (NaN / Infinity are errors)."""

    def refuse(const):
        raise AssertionError(f"non-strict JSON constant {const}")

    return json.loads(text, parse_constant=refuse)


def invoke(*args: str):
    result = CliRunner().invoke(app, list(args))
    if result.exception is not None and not isinstance(result.exception, SystemExit):
        raise AssertionError(f"pfea {' '.join(args)} raised {result.exception!r}")
    assert "Traceback" not in result.output
    return result


def test_square_brackets_in_the_instruction_are_text():
    text = "[/x] put the apple [red] on the red plate"
    result = invoke("run", "--scene", "5", text)
    assert result.exit_code == 1
    assert text in " ".join(result.output.split())


@pytest.fixture
def llm_config(tmp_path, server):
    path = tmp_path / "config.toml"
    path.write_text(
        '[agent]\nbrain = "openai"\nfallback = ""\nmax_attempts = 1\n'
        f'[llm]\nbase_url = "{server.base_url}"\ntimeout_s = 5.0\nmax_retries = 0\n'
        "vision = false\n"
    )
    return str(path)


def plan(text: str = "Put the apple on the red plate.") -> str:
    # a step that does not ground as it stands (a third argument pick_place does not take): the
    # converter is asked for its code
    step = {"text": text, "skill": "pick_place", "args": ["apple", "red plate", "gently"]}
    return json.dumps(
        {"objects": [], "message": "", "steps": [step], "expected_outcome": "apple on plate"}
    )


NOT_IN = "the apple is not in the red plate"
COMPLETE = json.dumps({"complete": True, "reason": "the apple is on the red plate"})


@pytest.mark.parametrize(
    "code",
    [
        pytest.param("vlamove.pick(5)", id="item 2: a number names the object"),
        pytest.param("vlamove.stack_on(1e9, -1e9)", id="item 2: floats"),
        pytest.param("say(1e309)", id="item 3: inf"),
        pytest.param("say(0x" + "f" * 3900 + ")", id="item 3: a 4,700-digit int"),
        pytest.param("import os", id="an import"),
    ],
)
def test_refused_code_and_a_complete_verdict_is_no_success(llm_config, server, code):
    """Item 8: the converter's code is refused twice, the evaluator says complete: rc 1, the
    refusal and its reason in --json, nothing ran."""
    server.enqueue(plan())
    server.enqueue(json.dumps({"code": code, "reply": "ok"}))
    server.enqueue(json.dumps({"code": code, "reply": "ok again"}))
    server.enqueue(COMPLETE)
    result = invoke("--config", llm_config, "run", "--scene", "5", "--json", "apple on plate")
    assert result.exit_code == 1, result.output
    data = strict(result.output[result.output.index("{") :])
    assert not data["success"] and not data["exit_success"]
    (attempt,) = data["attempts"]
    assert attempt["results"] == [] and attempt["programs"] == []
    # the planner's goal is checked on the scene (the LLM evaluator's "complete" is not asked
    # for); with no goal to check, "none of the steps ran" overrules it
    assert attempt["verdict"]["success"] is False
    assert attempt["verdict"]["reason"] in (NOT_IN, "none of the steps ran")
    (refusal,) = attempt["refused"]
    assert refusal["step"] == 1 and "rejected" in refusal["reason"]
    # the converter's last reply, cut to 2,000 characters where it is huge
    assert refusal["code"].startswith('{"code"') and len(refusal["code"]) <= 2000
    assert "ok again" in refusal["code"] or refusal["code"].endswith("…")


def test_refusals_are_spoken_in_text_mode_too(llm_config, server):
    server.enqueue(plan())
    server.enqueue(json.dumps({"code": "vlamove.pick(True)"}))
    server.enqueue(json.dumps({"code": "vlamove.pick(True)"}))
    server.enqueue(COMPLETE)
    result = invoke("--config", llm_config, "run", "--scene", "5", "apple on plate")
    out = " ".join(result.output.split())
    assert result.exit_code == 1
    assert "`obj` of vlamove.pick(obj) must be a string naming an object" in out
    assert ("none of the steps ran" in out or NOT_IN in out) and "Done" not in out


def test_an_unexpected_error_is_one_line(monkeypatch):
    from pfea_cli.rigs import open as rigs_open

    def broken(*args, **kwargs):
        raise KeyError("[red]boom")

    monkeypatch.setattr(rigs_open, "open_session", broken)
    result = invoke("run", "--scene", "5", "put the apple on the plate")
    assert result.exit_code == 1
    lines = [line for line in result.output.splitlines() if line.startswith("error:")]
    assert lines == [
        "error: internal error (KeyError: '[red]boom'); rerun with --debug for the traceback "
        "and report it"
    ]

"""The AST allow-list: good programs run in order; hostile ones are refused before any call."""

from __future__ import annotations

import pytest

from pfea_cli.messages import SkillResult
from pfea_cli.skills import sandbox
from pfea_cli.skills.api import SKILL_API
from pfea_cli.skills.sandbox import SandboxError, parse_program, run_program, strip_fences


class RecordingSkills:
    """Every SKILL_API name as a method that records its call; `fail` names skills that fail."""

    def __init__(self, fail: tuple[str, ...] = ()) -> None:
        self.calls: list[tuple[str, tuple]] = []
        self.fail = fail

    def _record(self, name: str, *args: object) -> SkillResult:
        self.calls.append((name, args))
        ok = name not in self.fail
        return SkillResult(name, args, ok, f"did {name}" if ok else f"{name} failed")

    def pick_place(self, obj, target):
        return self._record("pick_place", obj, target)

    def stack_on(self, obj, base):
        return self._record("stack_on", obj, base)

    def put_near(self, obj, reference, side=""):
        return self._record("put_near", obj, reference, side)

    def put_between(self, obj, first, second):
        return self._record("put_between", obj, first, second)

    def pick(self, obj):
        return self._record("pick", obj)

    def place(self, target):
        return self._record("place", target)

    def home(self):
        return self._record("home")

    def open_gripper(self):
        return self._record("open_gripper")

    def close_gripper(self):
        return self._record("close_gripper")

    def say(self, text):
        return self._record("say", text)


def test_parameters_cover_the_whole_api():
    assert set(sandbox.PARAMETERS) == set(SKILL_API)
    assert sandbox.PARAMETERS["pick_place"] == ("obj", "target")
    assert sandbox.PARAMETERS["home"] == ()


def test_good_program_runs_every_call_in_order():
    skills = RecordingSkills()
    source = (
        'vlamove.pick_place("apple", "red plate")\n'
        "vlamove.stack_on(obj='letter B block', base='letter A block')\n"
        "vlamove.pick('banana')\n"
        "vlamove.place(target='red plate')\n"
        "vlamove.open_gripper()\n"
        "vlamove.close_gripper()\n"
        "vlamove.home()\n"
        'say("Done.")\n'
        "# a comment is fine\n"
    )
    results = run_program(source, skills)
    assert [r.skill for r in results] == [
        "pick_place",
        "stack_on",
        "pick",
        "place",
        "open_gripper",
        "close_gripper",
        "home",
        "say",
    ]
    assert skills.calls[0] == ("pick_place", ("apple", "red plate"))
    # keyword arguments are bound to positions in API order
    assert skills.calls[1] == ("stack_on", ("letter B block", "letter A block"))
    assert all(r.ok for r in results)


def test_keywords_in_any_order_bind_by_name():
    calls = parse_program('vlamove.pick_place(target="bowl", obj="pear")')
    assert calls[0].args == ("pear", "bowl")


def test_execution_stops_at_first_failure():
    skills = RecordingSkills(fail=("stack_on",))
    source = 'vlamove.pick_place("a", "b")\nvlamove.stack_on("c", "d")\nvlamove.home()'
    results = run_program(source, skills)
    assert [r.ok for r in results] == [True, False]
    assert [c[0] for c in skills.calls] == ["pick_place", "stack_on"]


@pytest.mark.parametrize(
    "fenced",
    [
        '```python\nvlamove.pick_place("apple", "red plate")\n```',
        '```\nvlamove.pick_place("apple", "red plate")\n```',
        '  ```py\nvlamove.pick_place("apple", "red plate")```  ',
    ],
)
def test_code_fences_are_stripped(fenced):
    assert strip_fences(fenced).strip() == 'vlamove.pick_place("apple", "red plate")'
    assert parse_program(fenced)[0].skill == "pick_place"


def test_negative_numbers_and_bools_are_literals():
    # no current skill takes numbers; the literal check itself must still accept them
    assert sandbox.literal(parse_expr("-0.25"), 1) == -0.25
    assert sandbox.literal(parse_expr("True"), 1) is True


def parse_expr(text: str):
    import ast

    return ast.parse(text, mode="eval").body


HOSTILE = {
    "dunder import": "__import__('os').system('x')",
    "import": "import os\nvlamove.home()",
    "from import": "from os import system",
    "class escape": "vlamove.__class__.__bases__",
    "class escape call": "vlamove.__class__.__bases__[0].__subclasses__()",
    "open": "open('/etc/passwd')",
    "for loop": "for i in range(3):\n    vlamove.home()",
    "while": "while True:\n    vlamove.home()",
    "lambda": "(lambda: vlamove.home())()",
    "lambda arg": "vlamove.pick(lambda: 1)",
    "getattr": "getattr(vlamove, 'home')()",
    "attribute chain": "vlamove.arm.move_to(0.1, 0.2, 0.3)",
    "comprehension": "[vlamove.pick(x) for x in ('a', 'b')]",
    "comprehension arg": "vlamove.pick([x for x in 'ab'])",
    "walrus": "(x := vlamove.home())",
    "walrus arg": "vlamove.pick((x := 'apple'))",
    "kwargs": "vlamove.pick_place(**{'obj': 'a', 'target': 'b'})",
    "starred": "vlamove.pick_place(*['a', 'b'])",
    "dunder string": "vlamove.pick('__class__')",
    "fstring": "vlamove.pick(f'{vlamove}')",
    "subscript": "vlamove.pick(vlamove.__dict__['x'])",
    "nested call": "vlamove.pick(str(1))",
    "name arg": "vlamove.pick(apple)",
    "assignment": "x = 'apple'\nvlamove.pick(x)",
    "function def": "def f():\n    vlamove.home()\nf()",
    "unknown skill": "vlamove.self_destruct()",
    "other module": "os.system('x')",
    "method on literal": "'abc'.upper()",
    "exec": "exec('import os')",
    "eval": "eval('1')",
    "unknown kwarg": "vlamove.pick(obj='apple', speed=9)",
    "duplicate kwarg": "vlamove.pick('apple', obj='pear')",
    "too many args": "vlamove.home('now')",
    "missing arg": "vlamove.pick_place('apple')",
    "bare name": "vlamove",
    "bare string": "'hello'",
    "none arg": "vlamove.pick(None)",
    "bytes arg": "vlamove.pick(b'apple')",
    "list arg": "vlamove.pick(['apple'])",
    "if": "if True:\n    vlamove.home()",
    "with": "with open('x') as f:\n    pass",
    "try": "try:\n    vlamove.home()\nexcept Exception:\n    pass",
    "syntax error": "vlamove.pick('apple'",
    "null byte": "vlamove.home()\x00",
    "empty": "   \n# nothing\n",
    "control chars": "vlamove.pick('apple\\x1b[2J')",
    "await": "await vlamove.home()",
    "decorator class": "@vlamove.home\nclass A: pass",
    "binop": "vlamove.pick('a' + 'b')",
}


@pytest.mark.parametrize("name", sorted(HOSTILE))
def test_hostile_programs_are_rejected_and_nothing_runs(name):
    skills = RecordingSkills()
    # a good call first: the whole program is checked before anything is called
    source = "vlamove.home()\n" + HOSTILE[name] if name != "empty" else HOSTILE[name]
    with pytest.raises(SandboxError) as info:
        run_program(source, skills)
    reason = info.value.reason
    assert reason and "\n" not in reason
    assert skills.calls == []


def test_reasons_name_the_problem():
    def reason(src: str) -> str:
        with pytest.raises(SandboxError) as info:
            parse_program(src)
        return info.value.reason

    assert "import" in reason("import os")
    assert "for loop" in reason("for i in 'ab':\n    pass")
    assert "`open` is not a skill" in reason("open('/etc/passwd')")
    assert "attribute chains" in reason("vlamove.arm.move_to(1, 2, 3)")
    assert "no parameter `speed`" in reason("vlamove.pick(obj='a', speed=2)")
    assert "**kwargs" in reason("vlamove.pick(**kw)")
    assert "'__'" in reason("say('__import__')")
    assert "line 2" in reason("vlamove.home()\nx = 1")


def test_statement_limit():
    source = "\n".join(["vlamove.home()"] * 5)
    assert len(parse_program(source, max_calls=5)) == 5
    with pytest.raises(SandboxError, match="at most 4"):
        parse_program(source, max_calls=4)


def test_huge_or_deeply_nested_source_is_refused():
    with pytest.raises(SandboxError):
        parse_program("vlamove.pick(" + "(" * 3000 + "'a'" + ")" * 3000 + ")")
    with pytest.raises(SandboxError):
        parse_program("say('" + "a" * (sandbox.MAX_STRING_CHARS + 1) + "')")


def test_non_skillresult_is_a_type_error():
    class Bad(RecordingSkills):
        def home(self):
            return "ok"

    with pytest.raises(TypeError, match="must return SkillResult"):
        run_program("vlamove.home()", Bad())


def test_no_exec_eval_or_compile_in_the_sandbox():
    import ast
    import inspect

    tree = ast.parse(inspect.getsource(sandbox))
    called = {
        node.func.id
        for node in ast.walk(tree)
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name)
    }
    assert not called & {"exec", "eval", "compile", "__import__"}


# ---------------------------------------------------------- issue 15 items 2 and 3: argument kinds


CONFUSED = {
    # a number or boolean where a skill names an object (each raised AttributeError in grounding)
    "pick int": "vlamove.pick(5)",
    "pick bool": "vlamove.pick(True)",
    "pick_place ints": "vlamove.pick_place(0, 0)",
    "stack_on floats": "vlamove.stack_on(1e9, -1e9)",
    "stack_on small floats": "vlamove.stack_on(1.5, -2.0)",
    "place keyword number": "vlamove.place(target=3)",
    "put_near number reference": 'vlamove.put_near("apple", 7)',
    "put_near number side": 'vlamove.put_near("apple", "cup", 3)',
    "put_near bool side": 'vlamove.put_near("apple", "cup", side=False)',
    "put_near unknown side": 'vlamove.put_near("apple", "cup", side="up")',
    "put_near sentence side": 'vlamove.put_near("apple", "cup", side="to the north")',
    "empty phrase": 'vlamove.pick("")',
    "blank phrase": 'vlamove.pick_place("apple", "   ")',
    "say number": "say(42)",
    "say bool": "say(True)",
    # numbers that break JSON output or arithmetic
    "huge hex int": "say(0x" + "f" * 3900 + ")",
    "huge decimal int": "say(" + "9" * 3000 + ")",
    "inf float": "say(1e309)",
    "minus inf": "say(-1e309)",
    "big float": "say(1e300)",
}


@pytest.mark.parametrize("name", sorted(CONFUSED))
def test_arguments_of_the_wrong_kind_are_refused(name):
    skills = RecordingSkills()
    with pytest.raises(SandboxError) as info:
        run_program("vlamove.home()\n" + CONFUSED[name], skills)
    reason = info.value.reason
    assert reason.startswith("line 2: ") and "\n" not in reason and len(reason) < 300
    assert skills.calls == []


def test_kind_reasons_name_the_parameter_and_the_fix():
    def reason(src: str) -> str:
        with pytest.raises(SandboxError) as info:
            parse_program(src)
        return info.value.reason

    assert reason("vlamove.pick(5)") == (
        'line 1: `obj` of vlamove.pick(obj) must be a string naming an object, e.g. "apple", '
        "not a number"
    )
    assert "`target` of vlamove.pick_place(obj, target)" in reason('vlamove.pick_place("a", 0)')
    assert "not a boolean" in reason("vlamove.pick(False)")
    assert '"left", "right", "front", "behind" or "" (any)' in reason(
        'vlamove.put_near("a", "b", "up")'
    )
    assert "`text` of say(text) must be a string" in reason("say(3)")
    assert "finite and at most 1,000,000" in reason("say(1e309)")
    # a long wrong side is cut, not echoed whole
    assert len(reason('vlamove.put_near("a", "b", "' + "x" * 190 + '")')) < 200


def test_good_sides_and_sentences_pass():
    for side in ("", "left", "Right", " front ", "behind"):
        call = parse_program(f'vlamove.put_near("apple", "cup", side="{side}")')[0]
        assert call.args[2] == side
    assert parse_program('say("")')[0].args == ("",)
    assert parse_program('say("[red] is a colour, [/x] is not markup")')[0].skill == "say"


def test_every_parameter_has_a_kind():
    from pfea_cli.skills.api import PARAMETER_KINDS

    for params in sandbox.PARAMETERS.values():
        assert set(params) <= set(PARAMETER_KINDS)
    assert set(PARAMETER_KINDS.values()) == {"phrase", "side", "sentence"}


def test_number_literals_are_bounded():
    assert sandbox.literal(parse_expr("-1000000"), 1) == -1_000_000
    assert sandbox.literal(parse_expr("0.001"), 1) == 0.001
    for text in ("1000001", "-1e7", "1e309", "-1e309", "0x" + "f" * 100):
        with pytest.raises(SandboxError, match="finite"):
            sandbox.literal(parse_expr(text), 1)


class Exploding(RecordingSkills):
    """Skills that raise what a buggy skill or a broken device would."""

    def pick(self, obj):
        self.calls.append(("pick", (obj,)))
        raise AttributeError("'int' object has no attribute 'strip'")

    def home(self):
        self.calls.append(("home", ()))
        raise RuntimeError("line one\nline two " + "x" * 1000)


def test_an_exception_in_a_skill_is_a_failed_result_and_stops_the_program():
    skills = Exploding()
    results = run_program('vlamove.pick_place("a", "b")\nvlamove.pick("apple")\nsay("x")', skills)
    assert [(r.skill, r.ok) for r in results] == [("pick_place", True), ("pick", False)]
    assert results[1].args == ("apple",)
    assert results[1].message == (
        "pick failed unexpectedly (AttributeError: 'int' object has no attribute 'strip')"
    )
    assert [c[0] for c in skills.calls] == ["pick_place", "pick"]  # say never ran
    (home,) = run_program("vlamove.home()", skills)
    assert not home.ok and "\n" not in home.message and len(home.message) < 260

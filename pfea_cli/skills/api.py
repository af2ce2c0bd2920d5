"""The vlamove skill API as data: what generated programs may call, and the converter prompt's
API section. skills/vlamove.py implements exactly these; skills/sandbox.py allows only these."""

from __future__ import annotations

SKILL_API: dict[str, str] = {
    "pick_place": "vlamove.pick_place(obj, target): pick up `obj` and put it in/on `target` "
    "(a container, plate or another object); then return home.",
    "stack_on": "vlamove.stack_on(obj, base): pick up `obj` and set it squarely on top of `base`.",
    "put_near": 'vlamove.put_near(obj, reference, side=""): pick up `obj` and put it down on the '
    "table next to `reference`, 4-6 cm from it; `side` is where as the user sees the table: "
    '"left", "right", "front" (towards the user) or "behind"; "" takes the nearest free side. '
    "Fails, moving nothing, when there is no free spot; then returns home.",
    "put_between": "vlamove.put_between(obj, first, second): pick up `obj` and put it down on "
    "the table between `first` and `second`, next to both; fails, moving nothing, when there "
    "is no free spot; then returns home.",
    "pick": "vlamove.pick(obj): grasp `obj` and lift it.",
    "place": "vlamove.place(target): put the held object in/on `target` and release it.",
    "home": "vlamove.home(): move the arm to its home pose, out of the camera's view.",
    "open_gripper": "vlamove.open_gripper(): open the gripper.",
    "close_gripper": "vlamove.close_gripper(): close the gripper.",
    "say": "say(text): speak a short sentence to the user.",
}
"""Object arguments are phrases naming what the camera sees: 'apple', 'red plate',
'letter A block', 'hexagon block'."""

PARAMETER_KINDS: dict[str, str] = {
    "obj": "phrase",
    "target": "phrase",
    "base": "phrase",
    "reference": "phrase",
    "first": "phrase",
    "second": "phrase",
    "side": "side",
    "text": "sentence",
}
"""What each skill parameter takes (skills/sandbox.py checks every argument against it):
'phrase' a non-blank string naming an object, 'side' one of knowledge.geometry.SIDES or "" (any
side), 'sentence' a string to say. No skill takes numbers or booleans."""

"""What 'the biggest', 'the leftmost', 'the tallest' rank by: a number per perceived object, from
its extent and position as the camera sees them."""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

from pfea_cli.knowledge import geometry
from pfea_cli.messages import ObjectView

if TYPE_CHECKING:
    from pfea_cli.agent.resolve import Scene


def measure(quantity: str, scene: Scene) -> Callable[[ObjectView], float]:
    """How big / tall / far left an object is, from its perceived extent and position."""

    def size(o: ObjectView) -> float:
        return geometry.volume(o)

    def along(v: tuple[float, float], sign: float) -> Callable[[ObjectView], float]:
        return lambda o: sign * (o.position[0] * v[0] + o.position[1] * v[1])

    table: dict[str, Callable[[ObjectView], float]] = {
        "size": size,
        "height": lambda o: o.aabb_max[2] - o.aabb_min[2],
        "length": lambda o: max(o.aabb_max[0] - o.aabb_min[0], o.aabb_max[1] - o.aabb_min[1]),
        "sides": lambda o: float(o.attributes.get("sides") or 0),
        "letter": lambda o: float(ord(str(o.attributes.get("letter") or "~")[0])),
        "right": along(scene.right, 1.0),
        "left": along(scene.right, -1.0),
        "front": along(scene.front, 1.0),
    }
    return table.get(quantity, size)


_SIDE_DIRECTION = {"left_of": ("right", -1.0), "right_of": ("right", 1.0),
                   "in_front_of": ("front", 1.0), "behind": ("front", -1.0)}  # fmt: skip


def on_side(
    objs: list[ObjectView], anchor: ObjectView, side: str, scene: Scene
) -> list[ObjectView]:
    """'the fruit to the left of the cup': those more that way of the anchor than across, as
    the user sees it (the nearest of them is then the one meant)."""
    axis, sign = _SIDE_DIRECTION[side]
    u = scene.right if axis == "right" else scene.front
    a = anchor.position
    out = []
    for o in objs:
        d = (o.position[0] - a[0], o.position[1] - a[1])
        along = sign * (d[0] * u[0] + d[1] * u[1])
        if along > abs(d[0] * u[1] - d[1] * u[0]):  # within 45 degrees of that side
            out.append(o)
    if not out:
        from pfea_cli.agent.resolve import Refusal  # resolve ranks by these measures

        where = {"left_of": "to the left of", "right_of": "to the right of"}.get(side, side)
        raise Refusal(f"I see nothing {where.replace('_', ' ')} the {anchor.label}")
    return out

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

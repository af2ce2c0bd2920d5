"""What 'except ...' takes out of a description (and what 'but only ...' keeps of it)."""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

from pfea_cli.language.frames import Ref
from pfea_cli.messages import ObjectView

if TYPE_CHECKING:
    from pfea_cli.agent.resolve import Scene

Resolve = Callable[[Ref, "Scene", list[ObjectView]], list[ObjectView]]


def apply(ref: Ref, scene: Scene, chosen: list[ObjectView], resolve: Resolve) -> list[ObjectView]:
    """`chosen` without the exceptions of `ref`, and within its restrictions ('the blocks, but
    only the red ones': those of them; said after 'but', it was read as an exception and the
    blocks that are not red moved)."""
    from pfea_cli.agent.resolve import Refusal  # resolve applies these

    drop: set[str] = set()
    everything = list(scene.obs.objects)
    for ex in ref.exclude:
        if ex.quantity == "only":
            keep = {o.name for o in resolve(ex.with_(quantity="", plural=True), scene, chosen)}
            chosen = [o for o in chosen if o.name in keep]
            continue
        # 'everything except the cup and the plate': each named one on its own, so one not in
        # view (or the destination itself) does not lose the others
        parts = [ex.with_(names=(n,), name_words=ex.name_words[k : k + 1])
                 for k, n in enumerate(ex.names)] if ex.names else [ex]  # fmt: skip
        if ex.names and (ex.categories or ex.colors or ex.tags):
            parts = [ex]
        for part in parts:
            try:
                if among_these(part):  # 'the fruits except the biggest one': of the fruits
                    drop |= {o.name for o in resolve(part, scene, chosen)}
                    continue
                drop |= {o.name for o in resolve(part.with_(plural=True), scene, everything)}
            except Refusal:
                continue  # 'everything except the pear' with no pear in view: nothing to leave out
    return [o for o in chosen if o.name not in drop]


def among_these(ex: Ref) -> bool:
    """An exception picked out by rank among the objects said ('the biggest one', 'the
    leftmost', 'the one nearest the box'), not by what it is."""
    ranked = ex.superlative is not None or ex.ordinal is not None or ex.nearest is not None
    return ranked and not (ex.names or ex.categories or ex.tags or ex.colors)

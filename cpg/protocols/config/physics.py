"""The physics stage's config check: the physics settings' own validation (`cpg.physics.model.PhysicsSettings`, the
owner of those rules), and a steady window after the settling of every physics run."""

from __future__ import annotations

from typing import Any, Mapping

from cpg.errors import UserError
from cpg.protocols.config.checks import Checks

#: The physics runs that measure after physics.settle_s (each must be longer).
SETTLED_RUNS = (("physics", "validation", "duration_s"), ("physics", "validation", "knee_fault", "duration_s"),
                ("physics", "sensitivity", "duration_s"), ("physics", "search", "duration_s"))


def check(config: Mapping[str, Any], c: Checks) -> None:
    from cpg.physics.model import PhysicsSettings

    ph = config["physics"]
    try:
        PhysicsSettings.from_config({**ph["model"], "supply_v": ph["supply_v"]})
    except UserError as exc:
        text = str(exc)
        for prefix in ("physics.model.", "physics: "):
            text = text.removeprefix(prefix)
        key = next((k for k in ph["model"] if text.startswith(f"{k} ")), None)
        raise c.fail(["physics", "model"] + ([key] if key else []), text[len(key) + 1:] if key else text) from None
    for path in SETTLED_RUNS:
        node: Any = config
        for part in path:
            node = node.get(part) if isinstance(node, Mapping) else None
        if isinstance(node, (int, float)) and not ph["settle_s"] < node:
            raise c.fail(["physics", "settle_s"], f"{ph['settle_s']!r} s is not shorter than the run it settles "
                         f"({'.'.join(path)} = {node!r} s): nothing would be left to measure")

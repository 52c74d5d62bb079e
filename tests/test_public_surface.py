"""The public API as a checked-in snapshot: a change to a name, a signature or a class's members shows in review.

Regenerate after an intended change: ``make surface``.
"""

from __future__ import annotations

import difflib

import repik
from public_surface import SNAPSHOT, surface

#: the top level keeps to the verbs, their results, options, statuses and errors
MAX_TOP_LEVEL = 25


def test_top_level_is_small() -> None:
    assert len(repik.__all__) <= MAX_TOP_LEVEL
    assert len(set(repik.__all__)) == len(repik.__all__)


def test_every_exported_name_exists() -> None:
    import importlib

    import public_surface

    for modname in ["repik", *(f"repik.{s}" for s in public_surface.SUBMODULES)]:
        if importlib.util.find_spec(modname) is None:
            continue
        module = importlib.import_module(modname)
        missing = [n for n in module.__all__ if not hasattr(module, n)]
        assert not missing, f"{modname}.__all__ names what it does not define: {missing}"


def test_public_surface_matches_the_snapshot() -> None:
    now, then = surface(), SNAPSHOT.read_text()
    diff = "".join(difflib.unified_diff(then.splitlines(True), now.splitlines(True), "snapshot", "now"))
    assert now == then, f"the public API changed; if intended, run `make surface` and commit the file:\n{diff}"

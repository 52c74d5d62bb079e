"""The Examples sections of the public names' docstrings run and print what they say they print."""

from __future__ import annotations

import doctest
import importlib
import inspect

import pytest

import repik

SUBMODULES = ("robots", "loops", "tasks", "constraints", "trajectory", "viewer", "studies")


def _public() -> dict[str, object]:
    names: dict[str, object] = {f"repik.{n}": getattr(repik, n) for n in repik.__all__}
    for sub in SUBMODULES:
        mod = importlib.import_module(f"repik.{sub}")
        names.update({f"repik.{sub}.{n}": getattr(mod, n) for n in getattr(mod, "__all__", [])})
    documented = (inspect.isclass(v) or inspect.isfunction(v) for v in names.values())
    return {k: v for (k, v), ok in zip(names.items(), documented, strict=True) if ok and ">>>" in (v.__doc__ or "")}


EXAMPLES = _public()
SLOW = {"repik.search", "repik.optimal_loop", "repik.time_parametrize"}


@pytest.mark.parametrize(
    "name", [pytest.param(n, marks=pytest.mark.slow) if n in SLOW else n for n in sorted(EXAMPLES)]
)
def test_docstring_example(name: str) -> None:
    obj = EXAMPLES[name]
    finder = doctest.DocTestFinder(recurse=False)
    runner = doctest.DocTestRunner(optionflags=doctest.NORMALIZE_WHITESPACE)
    for test in finder.find(obj, name, globs={}):
        runner.run(test)
    assert runner.failures == 0, f"{name}: {runner.failures} failing example(s) (run doctest for the diff)"


def test_there_are_examples() -> None:
    assert len(EXAMPLES) >= 15

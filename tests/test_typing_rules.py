"""The type checker's exceptions are few and explained: no ``# type: ignore`` in the package (pyright does not
honour them, see pyproject.toml), and each ``# pyright: ignore[rule]`` names its rule with the reason in a
comment on the same line or the line above."""

from __future__ import annotations

import re
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src" / "repik"
IGNORE = re.compile(r"#\s*pyright:\s*ignore(\[[A-Za-z, ]+\])?")


def test_no_type_ignore_comments() -> None:
    found = [f"{p.relative_to(SRC)}:{i}" for p in SRC.rglob("*.py")
             for i, line in enumerate(p.read_text().splitlines(), 1) if "type: ignore" in line]  # fmt: skip
    assert not found, f"use '# pyright: ignore[rule]  # reason' instead: {found}"


def test_each_pyright_ignore_names_a_rule_and_a_reason() -> None:
    bad = []
    for p in SRC.rglob("*.py"):
        lines = p.read_text().splitlines()
        for i, line in enumerate(lines):
            m = IGNORE.search(line)
            if m is None:
                continue
            after = line[m.end() :].strip()
            above = lines[i - 1].strip() if i else ""
            if m.group(1) is None or not (after.startswith("#") or above.startswith("#")):
                bad.append(f"{p.relative_to(SRC)}:{i + 1}")
    assert not bad, f"a pyright ignore needs its rule and a reason comment: {bad}"

"""The README's Python example prints what the README says it prints."""

from __future__ import annotations

import contextlib
import io
import re
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def test_python_example_prints_the_documented_output() -> None:
    text = README.read_text()
    m = re.search(r"```python\n(.*?)```\n\n```\n(.*?)```", text, re.S)
    assert m is not None, "the README lost its Python example"
    code, expected = m.group(1), m.group(2)
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(code, str(README), "exec"), {})
    assert out.getvalue().strip().splitlines() == expected.strip().splitlines()

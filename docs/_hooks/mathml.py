"""MkDocs hook: the pages' LaTeX (``pymdownx.arithmatex`` in generic mode) rendered to MathML at build time.

The site then needs no script from a content-delivery network: it reads offline, and every browser with
MathML Core (Chromium 109+, Firefox, Safari) draws the equations.
"""

from __future__ import annotations

import html
import re

from latex2mathml.converter import convert

_BLOCK = re.compile(r'<div class="arithmatex">\s*\\\[(.*?)\\\]\s*</div>', re.S)
_INLINE = re.compile(r'<span class="arithmatex">\\\((.*?)\\\)</span>', re.S)


def _mathml(tex: str, display: str) -> str:
    return convert(html.unescape(tex).strip(), display=display)


def on_page_content(content: str, **_: object) -> str:
    """Replace the arithmatex wrappers of one page by MathML."""
    content = _BLOCK.sub(lambda m: f'<div class="math-block">{_mathml(m.group(1), "block")}</div>', content)
    return _INLINE.sub(lambda m: _mathml(m.group(1), "inline"), content)

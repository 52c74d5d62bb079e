"""MkDocs hook: the API reference follows the public surface, and every public name is documented.

The public surface is ``repik.__all__`` and the ``__all__`` of the named submodules (:data:`SUBMODULES`). The
hook

* expands ``<!-- api-top-level -->`` on the top-level reference page into one entry for each top-level name
  that no named submodule exports, and a table that points to the submodule pages for the others;
* warns (an error under ``mkdocs build --strict``) for a public name without a docstring, a parameter of its
  signature missing from the docstring's *Parameters* (numpy style), a function without *Returns*, and a public
  name that no reference page renders.
"""

from __future__ import annotations

import enum
import importlib
import inspect
import logging
import re
from typing import Any

from griffe import Docstring, DocstringSectionKind

log = logging.getLogger("mkdocs.plugins.repik_api")

#: the named submodules, each with a reference page ``reference/api/<name>.md``
SUBMODULES = ("robots", "loops", "tasks", "constraints", "trajectory", "viewer", "studies")

_SEEN: set[str] = set()
_ID = re.compile(r'id="(repik(?:\.\w+)+)"')


def _available() -> list[str]:
    out = []
    for sub in SUBMODULES:
        try:
            importlib.import_module(f"repik.{sub}")
        except ImportError:
            continue
        out.append(sub)
    return out


def public_names() -> dict[str, Any]:
    """Every public name, by the path its reference entry has (``repik.solve``, ``repik.robots.UrdfArm``)."""
    import repik

    names: dict[str, Any] = {}
    in_sub: set[int] = set()
    for sub in _available():
        mod = importlib.import_module(f"repik.{sub}")
        for n in getattr(mod, "__all__", []):
            obj = getattr(mod, n)
            names[f"repik.{sub}.{n}"] = obj
            in_sub.add(id(obj))
    for n in repik.__all__:
        obj = getattr(repik, n)
        if id(obj) not in in_sub:
            names[f"repik.{n}"] = obj
    return names


def _where(obj: Any) -> str | None:
    for path, o in public_names().items():
        if o is obj and path.count(".") == 2:
            return path
    return None


def _top_level_block() -> str:
    import repik

    own, pointers = [], []
    for n in repik.__all__:
        obj = getattr(repik, n)
        where = _where(obj)
        if where is None:
            own.append(f"::: repik.{n}\n")
        else:
            pointers.append(f"| `repik.{n}` | [`{where}`][{where}] |")
    table = "| name | documented as |\n|---|---|\n" + "\n".join(pointers) + "\n" if pointers else ""
    return (
        "## Names documented with their submodule\n\n" + table + "\n## Names of the top level\n\n" + "\n".join(own)
    )


def on_page_markdown(markdown: str, **_: Any) -> str:
    """Expand the top-level placeholder."""
    if "<!-- api-top-level -->" in markdown:
        markdown = markdown.replace("<!-- api-top-level -->", _top_level_block())
    return markdown


def on_page_content(html: str, **_: Any) -> str:
    """Remember which reference entries the pages render."""
    _SEEN.update(_ID.findall(html))
    return html


def _sections(obj: Any) -> dict[DocstringSectionKind, list[Any]]:
    doc = inspect.getdoc(obj) or ""
    out: dict[DocstringSectionKind, list[Any]] = {}
    for section in Docstring(doc).parse("numpy", warn_unknown_params=False, warnings=False):
        out.setdefault(section.kind, []).append(section.value)
    return out


def _documented(sections: dict[DocstringSectionKind, list[Any]]) -> set[str]:
    names = set()
    for kind in (DocstringSectionKind.parameters, DocstringSectionKind.attributes,
                 DocstringSectionKind.other_parameters):
        for value in sections.get(kind, []):
            names.update(p.name.lstrip("*") for p in value)
    return names


def _params(obj: Any) -> list[str]:
    if isinstance(obj, type) and (issubclass(obj, enum.Enum) or getattr(obj, "_is_protocol", False)):
        return []
    try:
        sig = inspect.signature(obj)
    except (TypeError, ValueError):
        return []
    return [p.name for p in sig.parameters.values() if p.name not in ("self", "cls") and not p.name.startswith("_")]


def _problems(path: str, obj: Any) -> list[str]:
    if not (inspect.isclass(obj) or inspect.isfunction(obj)):
        return []  # a constant or a type alias: documented by the string under its assignment
    if not inspect.getdoc(obj):
        return [f"{path}: no docstring"]
    sections = _sections(obj)
    missing = [p for p in _params(obj) if p not in _documented(sections)]
    out = [f"{path}: parameter {p!r} not in the docstring's Parameters" for p in missing]
    if inspect.isfunction(obj) and DocstringSectionKind.returns not in sections:
        if inspect.signature(obj).return_annotation not in ("None", None):
            out.append(f"{path}: no Returns section")
    return out


def on_post_build(**_: Any) -> None:
    """Warn for every undocumented public name and every public name without a reference entry."""
    for path, obj in public_names().items():
        for problem in _problems(path, obj):
            log.warning("undocumented: %s", problem)
        if path not in _SEEN:
            log.warning("no reference entry for %s", path)

"""MkDocs hook: the API reference follows the public surface, and every public name is documented.

The public surface is ``repik.__all__`` and the ``__all__`` of the named submodules (:data:`SUBMODULES`). The
hook

* expands ``<!-- api-top-level -->`` on the top-level reference page into one entry for each top-level name
  that no named submodule exports, and a table that points to the submodule pages for the others;
* warns (an error under ``mkdocs build --strict``) for a public name without a docstring, a parameter of its
  signature missing from the docstring's *Parameters* (numpy style), a function without *Returns*, and a public
  name that no reference page renders;
* turns the Sphinx roles some docstrings use (``:class:`~repik.robots.UrdfArm` ``, ``:func:`check_all` ``),
  which Markdown leaves as text, into code that links to the name's reference entry where the site has one
  (an optional cross-reference: a name without an entry stays code, with no warning).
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
#: a Sphinx role as Markdown renders it: ``:func:<code>~repik.x.y</code>``, or ``title <target>`` inside
_ROLE = re.compile(
    r":(?:func|class|meth|attr|mod|data|exc|obj):<code>"
    r"(?:(?P<label>[^<&]+?)\s*&lt;(?P<target>[\w.]+)&gt;|(?P<tilde>~?)(?P<path>[\w.]+)(?P<call>\(\))?)</code>"
)
_TARGETS: dict[str, Any] = {}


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
    """Sphinx roles as links; remember which reference entries the pages render."""
    html = _ROLE.sub(_role_link, html)
    _SEEN.update(_ID.findall(html))
    return html


def _role_link(match: re.Match[str]) -> str:
    if match["target"]:
        path, title = match["target"], match["label"]
    else:
        path = match["path"]
        title = (path.rsplit(".", 1)[-1] if match["tilde"] else path) + (match["call"] or "")
    target = _reference(path)
    code = f"<code>{title}</code>"
    return f'<autoref identifier="{target}" optional>{code}</autoref>' if target else code


def _targets() -> dict[str, Any]:
    """The reference entries a role can point to: every public name and its public members, by path."""
    if not _TARGETS:
        for path, obj in public_names().items():
            _TARGETS[path] = obj
            if inspect.isclass(obj):
                _TARGETS.update({f"{path}.{m}": getattr(obj, m, None) for m in dir(obj) if not m.startswith("_")})
        for sub in _available():
            _TARGETS[f"repik.{sub}"] = importlib.import_module(f"repik.{sub}")
    return _TARGETS


def _reference(path: str) -> str | None:
    """The entry a role's ``path`` names: itself, the public path of the same object (``repik.tracking.result
    .TrackResult`` is documented as ``repik.TrackResult``), or the one public path ending in an unqualified
    name; ``None`` when the site has no entry for it."""
    targets = _targets()
    if path in targets:
        return path
    if path.startswith("repik."):
        head, _, member = path.rpartition(".")
        for obj_path, attr in ((path, ""), (head, member)):
            obj = _import(obj_path)
            for public, o in targets.items() if obj is not None else ():
                if o is obj and (not attr or f"{public}.{attr}" in targets):
                    return f"{public}.{attr}" if attr else public
    parts = path.split(".")  # unqualified, or a path that has moved since: the one entry ending the same way
    for tail in (".".join(parts[-2:]), parts[-1]):
        ends = [t for t in targets if t.endswith("." + tail)]
        if len(ends) == 1:
            return ends[0]
    return None


def _import(path: str) -> Any:
    """The object at a dotted ``path`` (a module, then attributes), or ``None``."""
    parts = path.split(".")
    for k in range(len(parts), 0, -1):
        try:
            obj: Any = importlib.import_module(".".join(parts[:k]))
        except ImportError:
            continue
        for name in parts[k:]:
            obj = getattr(obj, name, None)
        return obj
    return None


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

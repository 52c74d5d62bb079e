"""The public surface of repik as text: the top-level ``__all__`` and each named submodule's ``__all__``, with
every function's signature and every class's constructor, public methods and properties.

``tests/test_public_surface.py`` compares it with the checked-in snapshot ``tests/data/public_surface.txt``,
so a change to the public API shows in review. After an intended change, regenerate the snapshot with

    make surface        (or: PYTHONPATH=src python tests/public_surface.py --write)
"""

from __future__ import annotations

import enum
import importlib
import importlib.util
import inspect
import re
import sys
from pathlib import Path
from typing import Any

#: the named submodules of the public API (``repik.tasks`` is listed once it exists)
SUBMODULES = (
    "augmentation",
    "constraints",
    "families",
    "loops",
    "robots",
    "studies",
    "tasks",
    "tracking",
    "trajectory",
    "viewer",
)
SNAPSHOT = Path(__file__).parent / "data" / "public_surface.txt"


def _signature(obj: Any) -> str:
    try:
        text = str(inspect.signature(obj))
    except (TypeError, ValueError):  # a builtin or an extension type without a signature
        return "(...)"
    return re.sub(r" at 0x[0-9a-fA-F]+", "", text)  # function and object defaults print their address


def _class_lines(cls: type) -> list[str]:
    bases = ", ".join(b.__name__ for b in cls.__bases__ if b is not object)
    lines = [f"class {cls.__name__}({bases})" if bases else f"class {cls.__name__}"]
    if issubclass(cls, enum.Enum):
        lines += [f"    {m.name} = {m.value!r}" for m in cls]
        return lines
    if "__init__" in vars(cls) or "__dataclass_fields__" in vars(cls) or "__new__" in vars(cls):
        lines.append(f"    __init__{_signature(cls)}")
    for name, member in sorted(vars(cls).items()):
        if name.startswith("_"):
            continue
        if isinstance(member, property):
            lines.append(f"    {name}: property")
        elif isinstance(member, (staticmethod, classmethod)):
            lines.append(f"    {name}{_signature(member.__func__)}  [{type(member).__name__}]")
        elif inspect.isfunction(member):
            lines.append(f"    {name}{_signature(member)}")
    return lines


def _describe(name: str, obj: Any) -> list[str]:
    if inspect.isclass(obj):
        return _class_lines(obj)
    if callable(obj):
        return [f"def {name}{_signature(obj)}"]
    return [f"{name}: {type(obj).__name__}"]


def _module_lines(modname: str) -> list[str]:
    module = importlib.import_module(modname)
    names = list(getattr(module, "__all__", []))
    lines = [f"## {modname} ({len(names)} names)"]
    for name in sorted(names):
        lines += _describe(name, getattr(module, name))
    return lines


def surface() -> str:
    """The whole public surface, one line per name (and per member of a class)."""
    lines = _module_lines("repik")
    for sub in SUBMODULES:
        modname = f"repik.{sub}"
        if importlib.util.find_spec(modname) is None:
            continue
        lines += ["", *_module_lines(modname)]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    text = surface()
    if "--write" in sys.argv[1:]:
        SNAPSHOT.write_text(text)
        print(f"wrote {SNAPSHOT} ({text.count(chr(10))} lines)")
    else:
        sys.stdout.write(text)

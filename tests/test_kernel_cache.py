"""Where the compiled kernels are cached when the usual folders cannot be written, and compile failures."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import numba as nb
import numpy as np
import pytest

import repik
from repik._kernel_cache import KernelCompileError, compiled_call
from repik.errors import RepikError

pytestmark = pytest.mark.slow  # each test starts Python processes

COMPILING = "repik: compiling repik's kernels, once: ~"

_SCRIPT = """
import numpy as np
import repik.robots.chain, repik.tracking.compiled  # every kernel module defines its kernels on import
from repik._kernel_cache import cache_dir
from repik._linalg_kernels import null_rows
J = np.random.default_rng(0).normal(size=(5, 1, 3))
print("CACHE", cache_dir())
print("STATUS", "ok" if np.allclose(np.einsum("kmn,krn->kmr", J, null_rows(J)), 0.0) else "wrong")
"""


def _unwritable_package(tmp_path: Path) -> Path:
    """A copy of the repik package whose ``__pycache__`` folders are files: nothing can be cached next to the
    sources, even for a superuser (a mode of 0o555 would not stop root)."""
    dst = tmp_path / "site" / "repik"
    shutil.copytree(Path(repik.__file__).parent, dst, ignore=shutil.ignore_patterns("__pycache__"))
    for folder in [dst, *[p for p in dst.rglob("*") if p.is_dir()]]:
        (folder / "__pycache__").write_text("not a folder")
    return dst.parent


def _run(site: Path, env_extra: dict[str, str], drop: tuple[str, ...] = ()) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if k not in drop and not k.startswith("NUMBA_")}
    env.update(env_extra)
    env["PYTHONPATH"] = str(site)
    env["PYTHONDONTWRITEBYTECODE"] = "1"
    return subprocess.run(
        [sys.executable, "-c", _SCRIPT], capture_output=True, text=True, env=env, timeout=1200, check=False
    )


def test_cache_falls_back_to_a_temporary_folder_without_home(tmp_path: Path) -> None:
    """Package folder unwritable and HOME unset (or not writable): the kernels compile, are cached in a
    temporary folder, and one line on stderr says where."""
    site = _unwritable_package(tmp_path)
    blocked = tmp_path / "a_file"
    blocked.write_text("")
    tmpdir = tmp_path / "tmp"
    tmpdir.mkdir()
    out = _run(site, {"HOME": str(blocked / "home"), "TMPDIR": str(tmpdir)}, drop=("REPIK_CACHE_DIR",))
    assert out.returncode == 0, out.stderr
    assert "STATUS ok" in out.stdout
    cache = out.stdout.split("CACHE ")[1].split()[0]
    assert Path(cache).parent == tmpdir
    assert any(Path(cache).rglob("*.nbi")), "nothing was cached"
    lines = [line for line in out.stderr.splitlines() if line.strip() and COMPILING not in line]
    assert len(lines) == 1 and "REPIK_CACHE_DIR" in lines[0], out.stderr
    # HOME unset altogether: the same fallback
    out = _run(site, {"TMPDIR": str(tmpdir)}, drop=("REPIK_CACHE_DIR", "HOME"))
    assert out.returncode == 0, out.stderr
    assert "STATUS ok" in out.stdout


def test_cache_folder_from_the_environment(tmp_path: Path) -> None:
    site = _unwritable_package(tmp_path)
    folder = tmp_path / "kernels"
    out = _run(site, {"REPIK_CACHE_DIR": str(folder)})
    assert out.returncode == 0, out.stderr
    assert out.stdout.split("CACHE ")[1].split()[0] == str(folder)
    assert any(folder.rglob("*.nbi"))
    # a cold cache: one line says that the kernels compile, and where they go; from the cache: nothing
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and COMPILING in lines[0] and str(folder) in lines[0], out.stderr
    again = _run(site, {"REPIK_CACHE_DIR": str(folder)})
    assert again.returncode == 0 and again.stderr.strip() == "", again.stderr


def test_a_compile_failure_is_one_clear_error() -> None:
    @nb.njit
    def broken(x):  # type: ignore[no-untyped-def]
        return x.no_such_attribute  # numba cannot type this

    with pytest.raises(KernelCompileError) as exc:
        compiled_call(broken, np.zeros(3))
    assert isinstance(exc.value, RepikError)
    message = str(exc.value)
    assert "\n" not in message
    assert message.startswith("numba could not compile repik's kernel broken:")


@pytest.mark.parametrize("in_tree", [True, False])
def test_kernels_compiled_from_other_sources_are_dropped(tmp_path: Path, in_tree: bool) -> None:
    """numba checks a cached kernel against its own file only; repik's kernels inline other modules' functions,
    so a change to any kernel module drops every cached kernel of the package (and only those), once."""
    from repik._kernel_cache import FINGERPRINT_FILE, _cache_folder, drop_stale_kernels

    root = tmp_path / "pkg"
    (root / "sub").mkdir(parents=True)
    (root / "kern.py").write_text("import numba as nb\n@nb.njit(cache=True)\ndef f(x):\n    return x\n")
    (root / "sub" / "chain.py").write_text("import numba as nb\n@nb.njit\ndef g(x):\n    return x\n")
    (root / "plain.py").write_text("x = 1\n")
    cache = None if in_tree else str(tmp_path / "cache")
    stale = [_cache_folder(root, cache) / "kern.f-3.py311.nbi", _cache_folder(root, cache) / "kern.f-3.py311.1.nbc",
             _cache_folder(root, cache) / "kern.f-3.py311.nbi.chain-mode0", _cache_folder(root / "sub", cache) /
             "chain.g-3.py311.nbi"]  # fmt: skip
    kept = [_cache_folder(root, cache) / "plain.cpython-311.pyc", _cache_folder(root, cache) / "repik-fits.json"]

    def populate() -> None:
        for f in stale + kept:
            f.parent.mkdir(parents=True, exist_ok=True)
            f.write_text("x")

    populate()
    assert drop_stale_kernels(cache, root)  # no fingerprint yet: whatever is there may be stale
    assert not any(f.exists() for f in stale) and all(f.exists() for f in kept)
    assert (_cache_folder(root, cache) / FINGERPRINT_FILE).exists()
    populate()
    assert not drop_stale_kernels(cache, root)  # the same sources: the cache stays
    assert all(f.exists() for f in stale)
    (root / "sub" / "chain.py").write_text("import numba as nb\n@nb.njit\ndef g(x):\n    return 2 * x\n")
    assert drop_stale_kernels(cache, root)  # an inlined module changed: the kernels of every module go
    assert not any(f.exists() for f in stale) and all(f.exists() for f in kept)
    (root / "plain.py").write_text("x = 2\n")
    populate()
    assert not drop_stale_kernels(cache, root)  # a module without kernels does not count

"""``--html`` and ``--animate`` on ``solve``, ``search``, ``optimal`` and ``compare``: one option group, output
paths checked before any work, the files written and recorded in the JSON."""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path
from typing import Any

import pytest

from repik.cli import main
from repik.cli.options import Problem

pytestmark = pytest.mark.slow

pytest.importorskip("meshcat", reason="--html needs meshcat (pip install 'repik[viewer]')")

ARM3 = ("--arm", "1,1,1", "--circle", "1.5,0.5,0.9")
Q3 = "51,-34,-52"
QUICK = {
    "solve": ("solve", *ARM3, "--q-init", Q3),
    "search": ("search", *ARM3, "--samples", "30", "--refine", "0"),
    "optimal": ("optimal", *ARM3, "--q-init", Q3),
    "compare": ("compare", *ARM3, "--q-init", Q3, "--families", "linear", "--search-entries", "0"),
}


def run(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, Any, str]:
    code = main(list(args))
    out = capsys.readouterr()
    try:
        payload = json.loads(out.out)
    except json.JSONDecodeError:
        payload = out.out
    return code, payload, out.err


@pytest.mark.parametrize("command", list(QUICK))
@pytest.mark.parametrize(
    ("extra", "option"),
    [
        (("--html", "{tmp}/x.png"), "--html"),
        (("--html", "{tmp}/no/such/x.html"), "--html"),
        (("--html", "{tmp}"), "--html"),
        (("--animate", "{tmp}/x.avi"), "--animate"),
        (("--animate", "{tmp}/no/such/x.gif"), "--animate"),
        (("--html", "{tmp}/x.html", "--cycles", "0"), "--cycles"),
    ],
)
def test_bad_output_paths_exit_2_before_any_work(
    capsys: pytest.CaptureFixture[str],
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    command: str,
    extra: tuple[str, ...],
    option: str,
) -> None:
    def no_work(self: Problem) -> None:
        raise AssertionError("the robot was built before the output paths were checked")

    monkeypatch.setattr(Problem, "build", no_work)  # every command builds its robot first, then computes
    args = [*QUICK[command], *(e.replace("{tmp}", str(tmp_path)) for e in extra)]
    code, _, err = run(capsys, *args, "--points", "60")
    assert code == 2
    assert err.startswith(f"repik: error: {option}")
    assert err.count("\n") == 1
    assert list(tmp_path.iterdir()) == []


def test_mp4_without_ffmpeg_names_the_program(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(shutil, "which", lambda name: None)  # as on a machine without ffmpeg
    code, _, err = run(capsys, *QUICK["solve"], "--animate", str(tmp_path / "x.mp4"))
    assert code == 2
    assert err.startswith("repik: error: --animate") and "ffmpeg" in err
    assert list(tmp_path.iterdir()) == []


def test_solve_pinv_writes_page_and_gif(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    html, gif = tmp_path / "loop.html", tmp_path / "loop.gif"
    code, p, _ = run(
        capsys, *QUICK["solve"], "--method", "pinv", "--points", "60", "--json",
        "--html", str(html), "--animate", str(gif), "--cycles", "2",
    )  # fmt: skip
    assert code == 0
    assert p["html"] == str(html) and p["animation"] == str(gif)
    text = html.read_text()
    assert "MeshCat.Viewer" in text and "pinv" in text
    assert gif.stat().st_size > 10_000
    from PIL import Image

    assert Image.open(gif).n_frames == 2 * 4 * 12 + 1  # two passes of 4 s at 12 frames a second


@pytest.mark.parametrize("command", ["search", "optimal", "compare"])
def test_other_commands_write_the_page(capsys: pytest.CaptureFixture[str], tmp_path: Path, command: str) -> None:
    html = tmp_path / "loop.html"
    code, p, _ = run(capsys, *QUICK[command], "--points", "60", "--json", "--html", str(html), "--cycles", "1")
    assert code == 0
    assert p["html"] == str(html)
    text = html.read_text()
    labels = re.findall(r"</span>([^<]+)</div>", text)
    if command == "compare":  # the closed augmented loop beside the drifting pseudo-inverse
        assert labels[0].startswith("augmented linear: closes") and labels[1].startswith("pinv (eq. 4)")
    elif command == "search":
        assert labels[0].startswith("shortest")
    else:
        assert labels[0].startswith("optimal closed loop")

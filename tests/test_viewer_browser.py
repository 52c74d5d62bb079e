"""The viewer's page in a real browser: headless Chromium screenshots at two times of the animation.

The screenshots stay in ``out/browser/`` (git-ignored) for CI to keep as artefacts. Skipped, with the reason,
only where no Chromium is installed (``.ci/run`` installs Debian's ``chromium`` when it can).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import repik
from repik.errors import InvalidArgumentError

pytest.importorskip("meshcat", reason="the viewer needs meshcat (pip install 'repik[viewer]')")
Image = pytest.importorskip("PIL.Image", reason="reading the screenshots needs Pillow")

from repik.viewer import example_robot_urdf, write_html  # noqa: E402
from repik.viewer.browser import CHROMIUM_NAMES, find_chromium, screenshot  # noqa: E402

ARTEFACTS = Path(__file__).resolve().parents[1] / "out" / "browser"
SIZE = (1000, 700)

pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(
        find_chromium() is None, reason=f"no Chromium to run the page in (none of {', '.join(CHROMIUM_NAMES)} on PATH)"
    ),
]


def swing(q0: np.ndarray, samples: int = 61, amplitude: float = 0.6) -> np.ndarray:
    s = np.linspace(0.0, 1.0, samples)[:, None]
    return q0 + amplitude * np.sin(2 * np.pi * s + np.arange(q0.size)[None, :])


def shots(page: Path, name: str, times_ms: tuple[int, int]) -> list[np.ndarray]:
    ARTEFACTS.mkdir(parents=True, exist_ok=True)
    out = []
    for t in times_ms:
        png = screenshot(page, ARTEFACTS / f"{name}-{t}ms.png", virtual_time_ms=t, size=SIZE)
        img = np.asarray(Image.open(png).convert("RGB"), dtype=np.int16)
        assert img.shape == (SIZE[1], SIZE[0], 3)
        out.append(img)
    return out


def region(img: np.ndarray, x: tuple[float, float], y: tuple[float, float]) -> np.ndarray:
    h, w = img.shape[:2]
    return img[int(y[0] * h) : int(y[1] * h), int(x[0] * w) : int(x[1] * w)]


def changed(a: np.ndarray, b: np.ndarray) -> float:
    """Fraction of pixels that differ by more than 40 in some channel."""
    return float(np.mean(np.max(np.abs(a - b), axis=-1) > 40))


def test_planar_arms_are_drawn_and_move(tmp_path: Path) -> None:
    arm = repik.robots.PlanarArm((1.0, 1.0, 1.0, 1.0))
    q0 = np.deg2rad([28.3, -6.7, -21.6, -20.0])
    page = write_html(
        arm,
        [swing(q0), swing(q0, amplitude=0.3)],
        loop=repik.loops.Circle((2.5, 0.5), 1.25),
        path_labels=["first", "second"],
        duration=4.0,
        out=tmp_path / "planar.html",
    )
    a, b = shots(page, "planar", (700, 2500))
    # the scene is centred; the legend (top left) and the controls (top right) are outside this box
    box = ((0.05, 0.78), (0.22, 0.98))
    for img in (a, b):
        r = region(img, *box)
        blue = (r[..., 2] - r[..., 0] > 60) & (r[..., 2] > 100)  # the first path's stick figure
        red = (r[..., 0] - r[..., 2] > 60) & (r[..., 0] > 150)  # the second's
        assert blue.sum() > 400, blue.sum()
        assert red.sum() > 400, red.sum()
    assert changed(region(a, *box), region(b, *box)) > 2e-3


def test_panda_meshes_are_drawn_and_move(tmp_path: Path) -> None:
    try:
        urdf = example_robot_urdf("panda")
    except InvalidArgumentError as exc:
        pytest.skip(f"needs the example-robot-data package: {exc.message}")
    arm = repik.robots.UrdfArm(urdf, tip="panda_link8")
    q0 = np.deg2rad([0, -17.19, 0, -126.05, 0, 114.59, 44.69])
    page = write_html(
        arm,
        swing(q0, amplitude=0.5),
        loop=repik.loops.Circle3D((0.37, 0.0, 0.52), (0, 0, 1), 0.1),
        duration=4.0,
        ghost=False,
        out=tmp_path / "panda.html",
    )
    a, b = shots(page, "panda", (700, 2500))
    box = ((0.2, 0.75), (0.1, 0.95))
    arm_box = ((0.4, 0.6), (0.3, 0.7))  # where the arm stands, whatever the time of the animation
    for img in (a, b):
        # the meshes are neutral grey, lit; the background is white above and blue-grey below, its grid lines
        # grey but thin (1 to 2 % of the pixels of a box without the arm)
        r = region(img, *arm_box)
        grey = (np.abs(r[..., 2] - r[..., 0]) < 8) & (r.max(axis=-1) < 235)
        assert grey.mean() > 0.08, grey.mean()
    assert changed(region(a, *box), region(b, *box)) > 2e-3

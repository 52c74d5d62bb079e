"""Make docs/panda_loop.png and report the page size: the example-robot-data Panda (visual meshes) on the
circle of the README, the augmented loop beside the pseudo-inverse loop over three passes, drawn by
repik.viewer.write_html and photographed by headless Chromium (repik.viewer.browser.screenshot).

    PYTHONPATH=src python docs/viewer_screenshot.py [out/panda_loop.html]
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

import repik
from repik.viewer import chain_cycles, example_robot_urdf, write_html
from repik.viewer.browser import screenshot

CYCLES = 3


def main() -> None:
    page = Path(sys.argv[1] if len(sys.argv) > 1 else "out/panda_loop.html")
    page.parent.mkdir(parents=True, exist_ok=True)
    arm = repik.robots.UrdfArm(example_robot_urdf("panda"), tip="panda_link8")
    loop = repik.loops.Circle3D((0.37, 0.0, 0.52), (0.0, 0.0, 1.0), 0.1)
    q_init = np.deg2rad([0, -17.19, 0, -126.05, 0, 114.59, 44.69])
    solved = repik.solve(arm, loop, q_init)
    aug = chain_cycles(lambda q: repik.track_augmented(arm, loop, q, solved.augmentation), solved.q_init, CYCLES)
    pinv = chain_cycles(lambda q: repik.track_pinv(arm, loop, q), solved.q_init, CYCLES)
    drift = np.rad2deg(np.max(np.abs(pinv[-1] - pinv[0])))
    closure = np.rad2deg(np.max(np.abs(aug[-1] - aug[0])))
    write_html(
        arm,
        [aug, pinv],
        loop=loop,
        path_labels=[
            f"augmented ({closure:.1e} deg off after {CYCLES} passes)",
            f"pseudo-inverse ({drift:.1f} deg drift)",
        ],
        duration=6.0 * CYCLES,
        title="repik: Franka Panda, repeatable vs drifting",
        out=page,
    )
    png = screenshot(page, Path("docs/panda_loop.png"), virtual_time_ms=15000, size=(1400, 800))
    print(f"{page}: {page.stat().st_size / 1e6:.2f} MB; {png}; closure {closure:.2e} deg, drift {drift:.2f} deg")


if __name__ == "__main__":
    main()

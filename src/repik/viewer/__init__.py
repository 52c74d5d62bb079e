"""See the loop: an animated 3-D scene of joint paths in one self-contained web page (meshcat's viewer) and
GIF/MP4 animations (matplotlib).

``write_html(robot, paths, out=..., loop=..., obstacles=...)`` needs the ``meshcat`` package (the ``viewer``
extra); ``animate(robot, paths, out="loop.gif" | "loop.mp4")`` needs only matplotlib (and ``ffmpeg`` for MP4).
"""

from repik.viewer.bodies import example_robot_urdf
from repik.viewer.frames import chain_cycles
from repik.viewer.html import scene_html, write_html
from repik.viewer.movie import animate

__all__ = ["animate", "chain_cycles", "example_robot_urdf", "scene_html", "write_html"]

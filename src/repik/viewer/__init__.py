"""See the loop: an animated 3-D scene in one self-contained web page (meshcat) and GIF/MP4 animations
(matplotlib)."""

from repik.viewer.html import scene_html, write_html

__all__ = ["scene_html", "write_html"]

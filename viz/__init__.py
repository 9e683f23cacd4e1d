"""Watch and plot brachiation runs: Meshcat viewer, standalone HTML, matplotlib figures.

- :mod:`brachio.viz.viewer`: :class:`Viewer`, the Meshcat scene; :mod:`brachio.viz.playback`:
  :func:`play` (live Meshcat) and :func:`export_html` (one self-contained HTML animation).
- :mod:`brachio.viz.plots`: the paper's figures 4–10 from :class:`~brachio.Trajectory`
  fields, :func:`save_paper_figures`.

Meshcat and matplotlib are imported only when a function needs them.
"""

from .playback import export_html, play
from .viewer import Viewer, ViewerError

__all__ = ["Viewer", "ViewerError", "export_html", "play"]

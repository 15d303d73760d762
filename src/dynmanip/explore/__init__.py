"""The interactive explorer: the capability of an arm, live in the browser.

``dynmanip explore`` serves a page where the joints and their speeds are
sliders and the acceleration polytope, the ellipsoids, the bias arrows and
the acceleration-radius ball move with them.  The work is split so that all
of it but the serving can be tested without a browser:

* :class:`Explorer` -- a robot with its control ranges and presets;
  :meth:`Explorer.frame` maps one state (q, qd) to a :class:`Frame`: the
  :func:`dynmanip.analyze` result and everything drawn of it (triangle
  meshes at the drawing scale, arrows, readouts);
* :mod:`._geometry` -- polytopes, ellipsoids and balls as triangle meshes;
* :mod:`._presets` -- the paper's Figure 1 and Figure 3 states;
* :mod:`._visuals` -- the URDF's visual meshes, read only from its package,
  and :mod:`._simplify` -- each thinned to a few thousand triangles;
* :func:`read_trajectory` -- the ``--trajectory`` CSV (case C's wider table too);
* :class:`ExplorerApp` -- the viser page around an Explorer (viser, an
  optional dependency in the ``[explore]`` extra, is imported only there,
  in :mod:`._scene` -- the scene nodes, updated in place -- and in
  :mod:`._wire` -- malformed client messages logged and skipped).
"""

from ._geometry import Mesh, Placement, ball_mesh, ellipsoid_mesh, polytope_edges, polytope_mesh
from ._model import DECIMALS, Explorer, Frame, Readouts, direction_from_angles, nice_scale
from ._presets import Preset, presets_for
from ._trajectory import read_trajectory
from ._visuals import Visual, load_meshes, read_visuals, resolve_mesh

__all__ = [
    "DECIMALS",
    "Explorer",
    "ExplorerApp",
    "Frame",
    "Mesh",
    "Placement",
    "Preset",
    "Readouts",
    "Visual",
    "ball_mesh",
    "direction_from_angles",
    "ellipsoid_mesh",
    "load_meshes",
    "nice_scale",
    "polytope_edges",
    "polytope_mesh",
    "presets_for",
    "read_trajectory",
    "read_visuals",
    "resolve_mesh",
]


def __getattr__(name: str):
    # ExplorerApp imports viser when it is made; keep "import dynmanip.explore" free of it.
    if name == "ExplorerApp":
        from ._app import ExplorerApp

        return ExplorerApp
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

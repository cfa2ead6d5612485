"""Bridge finite-element models: YAML → validated spec → element matrices → sparse M, K, C
over the free DOFs (restraints and rigid links eliminated), static solve and modal analysis.

Public entry points: :func:`load_bridge`, :func:`build_bridge`, :class:`BridgeModel`,
:func:`export_matrix_market`, :func:`from_openseespy`.

May import: numpy, scipy, the ground floor (``vbgen.errors``, ``vbgen.yamlio``,
``vbgen.atomic``). Must never import: the vehicle compiler, sympy, the road, the coupled system,
the solvers, the studies, the verification or the CLI.
"""

from .build import build_bridge, load_bridge
from .model import BridgeModel, ElementTable, NodeTable
from .mtx import export_matrix_market
from .openseespy import from_openseespy
from .spec import DIRS, load_spec

__all__ = ["BridgeModel", "ElementTable", "NodeTable", "build_bridge", "load_bridge",
           "export_matrix_market", "from_openseespy", "load_spec", "DIRS"]

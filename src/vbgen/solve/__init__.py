"""Linear algebra of a run: time integrators, linear solvers and sparse triangular kernels.

Owns: ``integrators`` (Wilson-θ, Newmark, HHT-α; their history and update, stability limits),
``solvers`` (the reference, fast low-rank and modal solvers of the coupled system),
``spectrum`` (a cheap upper bound on the highest frequency of a model, for the stability limit
of a conditionally stable scheme), ``sparse_lu`` (a sparse LU with compiled forward and back
substitutions) and ``jitdeps``
(numba's cache kept safe for compiled code that calls other files' kernels).

May import: the ground floor (``vbgen.errors``, ``vbgen.atomic``), numpy, scipy, numba.
Must never import: vehicles or lanes (``vbgen.vehicle``, ``vbgen.road``, ``vbgen.coupled``),
the bridge, sympy, jinja2, the studies or the CLI. A solver sees matrices and coupling blocks,
never what made them.
"""

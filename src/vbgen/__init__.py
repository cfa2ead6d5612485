"""vbgen: vehicle–bridge interaction by the fully computerized approach (Guo & Xu, 2001).

A vehicle is data (YAML); sympy derives its virtual work and the blocks of eq. (7); jinja2
templates render Numba kernels; a small runtime couples them with a sparse finite-element
bridge, road roughness and Wilson-θ time stepping.
"""

#: The one source of the version: pyproject.toml reads it (``dynamic = ["version"]``).
__version__ = "0.1.0"


def __getattr__(name):
    """Lazy exports: ``vbgen.simulate`` imports the runtime only when first used."""
    if name == "simulate":
        from .study.simulate import simulate
        return simulate
    raise AttributeError(f"module 'vbgen' has no attribute {name!r}")

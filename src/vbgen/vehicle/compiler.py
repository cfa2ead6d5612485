"""The vehicle compiler's driver: runs the stages in order and times each.

======  ==========  =================================  ====================================
stage   module      takes                              gives
======  ==========  =================================  ====================================
1       spec        vehicle YAML file                  VehicleSpec (validated)
2       model       VehicleSpec                        VehicleModel (q_full = T q_ind)
3       derive      VehicleModel                       per-element virtual-work Terms
4       extract     Terms                              VehicleBlocks (eq. 7, symbolic)
5       emit        VehicleBlocks                      module text (cse + jinja2)
6       write       text                               file (atomic, write-if-changed, check)
======  ==========  =================================  ====================================
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import scipy.linalg

from .derive import derive_terms
from .emit import render
from .extract import VehicleBlocks, extract_blocks
from .model import build_model
from .spec import VehicleSpec, load_vehicle
from .write import WriteResult, write_module


def build_blocks(spec: VehicleSpec, times: dict[str, float] | None = None) -> VehicleBlocks:
    """Stages 2–4: the symbolic blocks of eq. (7) of a validated spec.

    ``times`` (optional) receives the seconds spent in each stage.
    """
    times = {} if times is None else times
    t = time.perf_counter()
    model = build_model(spec)
    times["model"] = time.perf_counter() - t
    t = time.perf_counter()
    terms = derive_terms(model)
    times["derive"] = time.perf_counter() - t
    t = time.perf_counter()
    blocks = extract_blocks(model, terms)
    times["extract"] = time.perf_counter() - t
    return blocks


def natural_frequencies(blocks: VehicleBlocks, params: dict[str, float] | None = None,
                        numeric: dict | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Undamped natural frequencies (Hz, ascending) on rigid ground, contacts held fixed:
    eig(K, M). Also returns the mode shapes (columns, M-normalised)."""
    n = numeric if numeric is not None else blocks.numeric(params)
    w2, modes = scipy.linalg.eigh(n["K"], n["M"])
    return np.sqrt(np.clip(w2, 0.0, None)) / (2 * np.pi), modes


def header_path(path: str | Path) -> str:
    """The source path written into the header: as given if relative, else relative to the
    current folder when possible (no machine-specific absolute paths in committed files)."""
    p = str(path)
    if os.path.isabs(p):
        try:
            p = os.path.relpath(p)
        except ValueError:  # another drive on Windows
            pass
    return p.replace(os.sep, "/")


@dataclass
class CompileResult:
    """One compiled vehicle: its blocks, module text, stage times and summary figures."""

    source: str
    spec: VehicleSpec
    blocks: VehicleBlocks
    text: str
    times: dict[str, float]
    frequencies_hz: np.ndarray
    static_forces: np.ndarray
    module_path: Path | None = None
    write: WriteResult | None = None
    extra: dict = field(default_factory=dict)

    def summary(self) -> str:
        """Human-readable summary: DOFs, contacts, parameters, frequencies, stage times."""
        b = self.blocks
        lines = [f"vehicle {b.name} ({self.source})",
                 f"  DOFs ({b.nv}): {', '.join(b.dof_names)}",
                 f"  contacts ({b.nc}): " + ", ".join(
                     f"{n} ({t})" for n, t in zip(b.contact_names, b.contact_track)),
                 f"  parameters ({len(b.param_names)}): " + ", ".join(
                     f"{n}={v:g}" for n, v in zip(b.param_names, b.param_defaults)),
                 "  natural frequencies on rigid ground, undamped (Hz): " + ", ".join(
                     f"{f:.3f}" for f in self.frequencies_hz),
                 "  static contact forces (kN): " + ", ".join(
                     f"{f / 1e3:.2f}" for f in self.static_forces)
                 + f"  (total {self.static_forces.sum() / 1e3:.2f})",
                 "  stage times (s): " + ", ".join(f"{k} {v:.3f}" for k, v in self.times.items())]
        if self.write is not None:
            lines.append(f"  module {self.write.path}: {self.write.status}")
        return "\n".join(lines)


def compile_spec(spec: VehicleSpec, source: str | None = None,
                 times: dict[str, float] | None = None) -> CompileResult:
    """Stages 2–5 for a validated spec: blocks, summary figures and the module text."""
    times = {} if times is None else times
    source = header_path(source if source is not None else spec.source_path)
    blocks = build_blocks(spec, times)
    t = time.perf_counter()
    text = render(blocks, source_path=source)
    times["emit"] = time.perf_counter() - t
    numeric = blocks.numeric()
    freqs, _ = natural_frequencies(blocks, numeric=numeric)
    return CompileResult(source, spec, blocks, text, times, freqs, numeric["Fst"])


def compile_file(path: str | Path) -> CompileResult:
    """Stages 1–5 for one vehicle file (nothing written)."""
    times: dict[str, float] = {}
    t = time.perf_counter()
    spec = load_vehicle(path)
    times["spec"] = time.perf_counter() - t
    return compile_spec(spec, str(path), times)


def write_result(result: CompileResult, out_dir: str | Path, *, check: bool = False) -> WriteResult:
    """Stage 6: write (or check) ``<out_dir>/<name>.py`` for a compiled vehicle."""
    target = Path(out_dir) / f"{result.blocks.name}.py"
    t = time.perf_counter()
    refresh = f"vbgen compile {result.source} -o {header_path(out_dir)}"
    res = write_module(target, result.text, check=check, refresh=refresh)
    result.times["write"] = time.perf_counter() - t
    result.module_path = target
    result.write = res
    return res

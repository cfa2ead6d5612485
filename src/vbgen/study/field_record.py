"""The displacement field of a run: ``outputs.field`` read, recorded and put in response.nc.

A run records only the outputs a scenario names. ``outputs: {field: {every: 0.05}}`` (s), or
``{every_steps: 50}``, also records the whole bridge's nodal displacements every that often
(from t = 0), so the deck's displaced shape can be animated (``vbgen export-vtk RUNDIR``;
docs/vtk-export.md). The free-DOF state u_b is mapped to every node by the bridge model's
``u_full = T u_b``: a support gives zero, a rigid-link slave its master's rigid motion, a
rotation no element restrains zero.

In response.nc: ``field_displacement`` (field_time, node, component) in m and
``field_rotation`` (field_time, node, component) in rad, components x, y, z (translations
along / rotations about the global axes, docs/conventions.md); ``node_coordinates`` (node,
component) in m. ``field_time`` holds exactly the run's ``time`` values at the recorded steps.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import Problem
from ..validate import number

__all__ = ["FieldOutput", "parse_field", "field_recorder", "field_data", "FIELD_NAMES",
           "MAX_FIELD_VALUES"]

#: The names this output writes in response.nc (coordinates and variables).
FIELD_NAMES = ("field_time", "node", "component", "field_displacement", "field_rotation",
               "node_coordinates")
#: Most recorded field values (frames × nodes × 6) of one run: 800 MB of float64 in memory and
#: in response.nc, e.g. 10⁴ nodes at 1 300 frames; ``--lift-limits`` lifts it.
MAX_FIELD_VALUES = 100_000_000
_KEYS = {"every", "every_steps"}


@dataclass(frozen=True)
class FieldOutput:
    """``outputs.field``: record the nodal field every ``every_steps`` steps (from step 0)."""

    every_steps: int
    n_frames: int
    interval: float        # s: every_steps · dt


def parse_field(onode, bridge, dt: float, n_steps: int, problems: list[Problem]) -> FieldOutput | None:
    """``outputs.field`` of the scenario (None if absent or after a problem, appended to
    ``problems``): exactly one of ``every`` (s, ≥ dt; the nearest whole number of steps is
    taken) and ``every_steps`` (≥ 1), and at most :data:`MAX_FIELD_VALUES` values."""
    node = onode.get("field") if onode is not None else None
    if node is None:
        return None
    if not node.is_map():
        problems.append(node.problem("outputs.field must be a mapping",
                                     "write field: {every: 0.05} (seconds) or field: {every_steps: 10}"))
        return None
    n0 = len(problems)
    problems.extend(node.unknown_keys(_KEYS, "outputs.field"))
    given = [k for k in ("every", "every_steps") if node.has(k)]
    if len(given) != 1:
        problems.append(node.problem(
            "outputs.field needs exactly one of 'every' (s) and 'every_steps'" +
            (", got both" if len(given) == 2 else ""),
            "write field: {every: 0.05} (seconds) or field: {every_steps: 10}"))
        return None
    if given == ["every"]:
        every = number(node, "every", problems, positive=True,
                       unit="the interval in seconds between recorded fields, e.g. 0.05")
        if every is None:
            return None
        if every < dt * (1 - 1e-9):
            problems.append(node.problem(
                f"outputs.field.every = {every:g} s is shorter than the time step dt = {dt:g} s",
                f"give every ≥ {dt:g} s (a multiple of dt), or every_steps: 1 to record every step",
                key="every"))
            return None
        k = max(int(round(every / dt)), 1)
        key = "every"
    else:
        k = number(node, "every_steps", problems, positive=True, integer=True,
                   unit="the number of time steps between recorded fields, e.g. 10")
        if k is None:
            return None
        key = "every_steps"
    if len(problems) > n0:
        return None
    frames = n_steps // k + 1
    values = float(frames) * bridge.n_nodes * 6
    from .. import limits
    if values > (float("inf") if limits.lifted() else MAX_FIELD_VALUES):
        problems.append(node.problem(
            f"the displacement field every {k} step(s) ({k * dt:g} s) is {frames} frames of "
            f"{bridge.n_nodes} nodes × 6 DOFs = {values:.4g} values, beyond the limit "
            f"{MAX_FIELD_VALUES:.4g} ({MAX_FIELD_VALUES * 8 / 1e6:.0f} MB of float64)",
            f"give a larger interval: every ≥ {_larger(frames, k, dt, n_steps, bridge.n_nodes):.4g} s "
            "keeps within the limit; to record it on purpose, give --lift-limits", key=key))
        return None
    return FieldOutput(every_steps=k, n_frames=frames, interval=k * dt)


def _larger(frames: int, k: int, dt: float, n_steps: int, n_nodes: int) -> float:
    """The shortest interval (s) whose field stays within :data:`MAX_FIELD_VALUES`."""
    most = max(MAX_FIELD_VALUES // (6 * n_nodes) - 1, 1)     # frames after the first
    return max(int(np.ceil(n_steps / most)), k + 1) * dt


def field_recorder(sc, nb: int, arr: dict):
    """``record(k, u)`` for the time loop (None without ``outputs.field``): at every
    ``every_steps``-th step, frame k // every_steps of ``arr["_field"]`` (frames, nodes, 6)
    becomes ``T u[:nb]``, the bridge's full DOF vector per node."""
    fo = getattr(sc, "field_output", None)
    if fo is None:
        return None
    bridge = sc.bridge
    T = bridge.T.tocsr()
    buf = np.full((fo.n_frames, bridge.n_nodes, 6), np.nan)
    arr["_field"] = buf
    every = fo.every_steps

    def record(k, u):
        if k % every == 0 and k // every < fo.n_frames:
            buf[k // every] = (T @ u[:nb]).reshape(-1, 6)

    return record


def field_data(sc, arr, data: dict, coords: dict) -> None:
    """Add ``field_displacement``, ``field_rotation`` and ``node_coordinates`` (with the
    coordinates ``field_time``, ``node``, ``component``) to a run's dataset; the frames of a
    run that stopped early are those it reached (``arr["bd"]`` has one row per recorded step)."""
    fo = getattr(sc, "field_output", None)
    buf = arr.get("_field")
    if fo is None or buf is None:
        return
    n_done = arr["bd"].shape[0]
    frames = min((n_done - 1) // fo.every_steps + 1, fo.n_frames) if n_done else 0
    buf = buf[:frames]
    bridge = sc.bridge
    # the run's own time values at the recorded steps, so the two compare exactly
    times = np.asarray(coords["time"][1], float) if "time" in coords else \
        np.arange(n_done) * sc.integrator.dt
    coords["field_time"] = ("field_time", times[::fo.every_steps][:frames],
                            {"units": "s", "long_name": "time of the recorded displacement fields"})
    coords["node"] = ("node", [str(i) for i in bridge.nodes.ids])
    coords["component"] = ("component", ["x", "y", "z"])
    attrs = {"every_steps": fo.every_steps, "interval_s": fo.interval, "bridge_file": str(bridge.file)}
    data["field_displacement"] = (("field_time", "node", "component"), buf[:, :, :3],
                                  {"units": "m", "long_name": "nodal displacement along the global "
                                   "X, Y, Z axes (u_full = T u of the bridge's free DOFs)", **attrs})
    data["field_rotation"] = (("field_time", "node", "component"), buf[:, :, 3:],
                              {"units": "rad", "long_name": "nodal rotation about the global X, Y, Z "
                               "axes (right-hand rule)", **attrs})
    data["node_coordinates"] = (("node", "component"), np.asarray(bridge.nodes.xyz, float),
                                {"units": "m", "long_name": "node coordinates of the bridge model"})

"""Studies: what a user runs, from a scenario file to results on disk.

Owns: ``scenario`` (the scenario file: bridge, vehicles, lanes, roughness, outputs, validated),
``modules`` (the vehicle modules a scenario may load, verified before import, and the cache of
vehicles compiled on demand), ``vehicle_checks`` (a vehicle at a scenario's parameters is still
physical), ``simulate`` (one coupled run and its static companion), ``results`` (the labelled dataset,
summary and plots), ``sweep`` (parameter grids on Dask workers), ``comfort`` (ISO 2631-1
ride comfort from a run's vehicle response) and ``casestudy`` (the paper's case study: a sweep
of runs → Table 2, the impact factors and Figures 4-9).

May import: every room below it — the bridge (``vbgen.bridge``), the road, the coupled system,
the solvers, the vehicle compiler (a vehicle file is compiled on demand) — and the ground floor.
Must never import: the verification cases (``vbgen.verify``) or the CLI (``vbgen.commands``).
"""

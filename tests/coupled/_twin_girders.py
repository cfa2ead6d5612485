"""A small twin-girder 3D deck for the coupled tests: two concrete girders 4 m apart (node ids
1… and 101…), a cross beam at every other station, pinned at the first station and on rollers
at the others given; the tests append their own ``lanes:``."""


def twin_girder_deck(stations: int, length: float, rollers) -> str:
    """The bridge YAML without lanes: ``stations`` nodes a girder over ``length`` m, fixed in
    ux, uy, uz at station 1 and in uy, uz at each station of ``rollers``."""
    cross = "".join(f"  - {{type: beam, nodes: [{i}, {100 + i}], section: cross}}\n"
                    for i in range(1, stations + 1, 2))
    rolls = "".join(f"  - {{nodes: [{i}, {100 + i}], fix: [uy, uz]}}\n" for i in rollers)
    n = stations
    return f"""\
name: twin_girders
dimension: 3
materials:
  concrete: {{E: 3.45e10, nu: 0.2, density: 2500}}
sections:
  girder: {{material: concrete, A: 1.2, Iy: 0.6, Iz: 2.0, J: 0.15}}
  cross: {{material: concrete, A: 0.3, Iy: 0.02, Iz: 0.02, J: 0.01}}
nodes:
  - {{id_range: [1, {n}], from: [0, 2, 0], to: [{length:g}, 2, 0]}}
  - {{id_range: [101, {100 + n}], from: [0, -2, 0], to: [{length:g}, -2, 0]}}
elements:
  - {{id: gl, type: beam, chain: [1, {n}], section: girder, deck: true}}
  - {{id: gr, type: beam, chain: [101, {100 + n}], section: girder, deck: true}}
{cross}supports:
  - {{nodes: [1, 101], fix: [ux, uy, uz]}}
{rolls}damping: {{alpha: 0.3, beta: 2.0e-4}}
"""

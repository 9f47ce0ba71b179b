"""The paper, as values: Uñac, Vidales & Pugnaloni, *Effect of packing fraction on the
jamming of granular flow through small apertures*.

The one home of what the paper fixes: its Γ list, its openings, its box, its tapping
protocol and its Table 1 (shipped as ``granjam/data/unac2012_table1.csv``). The rules it
leaves open are the model's (:class:`granjam.Model`, preset ``"unac2012"``).
"""

from __future__ import annotations

from importlib import resources

import pandas as pd

from .protocol import Protocol
from .scene import Scene

__all__ = ["APERTURES", "GAMMAS", "PROTOCOL", "SCENE", "WIDTH", "table1"]

GAMMAS: tuple[float, ...] = (0.173, 0.224, 0.274, 0.316, 0.447, 0.548, 1.0, 1.414)
"""The tap intensities Γ of the paper's Table 1."""

APERTURES: tuple[float, ...] = (2.0, 2.25, 2.5, 2.75)
"""The opening widths D of the paper's Table 1, in diameters."""

SCENE: Scene = Scene()
"""The paper's box: "a rectangular box of width 24.78 d", a flat base, two walls."""

WIDTH: float = SCENE.width
"""The width of the paper's box, in diameters."""

PROTOCOL: Protocol = Protocol.paper()
"""The paper's protocol: 1500 disks, 10^3 taps of equilibration, 5 × 10^3 of production,
a packing saved every 10 taps (500 per Γ)."""


def table1() -> pd.DataFrame:
    """The paper's Table 1 in long form (``gamma``, ``phi``, ``D``, ``s``), from the copy
    shipped in the package (``granjam/data/unac2012_table1.csv``)."""
    with resources.files("granjam").joinpath("data/unac2012_table1.csv").open() as f:
        wide = pd.read_csv(f, comment="#")
    long = wide.melt(id_vars=["phi", "gamma"], var_name="col", value_name="s")
    long["D"] = long["col"].str.replace("s_D", "").astype(float)
    return long.drop(columns="col")

"""The paper, as values: Uñac, Vidales & Pugnaloni, *Effect of packing fraction on the
jamming of granular flow through small apertures*.

The one home of what the paper fixes: its Γ list, its openings, its box, its tapping
protocol and its Table 1 (shipped as ``granjam/data/unac2012_table1.csv``). The rules it
leaves open are the model's (:class:`granjam.Model`, preset ``"unac2012"``).
"""

from __future__ import annotations

from collections.abc import Iterable
from importlib import resources

import pandas as pd

from .protocol import Protocol
from .scene import Scene

__all__ = [
    "APERTURES",
    "DENSE_GAMMAS",
    "FIGURE_GAMMAS",
    "FIGURE_POINTS",
    "GAMMAS",
    "GAMMA_SETS",
    "PROTOCOL",
    "SCENE",
    "WIDTH",
    "gammas",
    "table1",
    "table1_cells",
]

GAMMAS: tuple[float, ...] = (0.173, 0.224, 0.274, 0.316, 0.447, 0.548, 1.0, 1.414)
"""The tap intensities Γ of the paper's Table 1."""

FIGURE_POINTS: dict[str, float] = {"fig1": 0.39, "fig7": 0.387, "fig8": 0.707}
"""The Γ at which the paper draws its single-Γ figures: the packings of Fig. 1, n(k) of
Fig. 7 and n_k(x) of Fig. 8 (none of them a Γ of Table 1)."""

DENSE_GAMMAS: tuple[float, ...] = (0.17, 0.2, 0.25, 0.3, 0.35, 0.42, 0.5, 0.6, 0.8, 0.9, 1.2, 1.7)
"""A grid from 0.17 to 1.7 that, with Table 1's Γ and :data:`FIGURE_POINTS`, draws φ(Γ),
the arches and ⟨s⟩(Γ) as curves (the paper's Figs. 2, 3 and 5), dense enough on the
order–disorder drop (0.3–0.6) to show where it falls. Points within 0.02 of a Γ already
in the set (0.4, 0.7) are left out."""

FIGURE_GAMMAS: tuple[float, ...] = tuple(sorted({*GAMMAS, *FIGURE_POINTS.values(), *DENSE_GAMMAS}))
"""Every Γ the paper's figures need, ascending: Table 1's, the single-Γ figures' and the
dense grid (``granjam reproduce --gammas figures``)."""

GAMMA_SETS: dict[str, tuple[float, ...]] = {"paper": GAMMAS, "figures": FIGURE_GAMMAS}
"""Named Γ lists for ``granjam reproduce --gammas NAME``: ``paper`` (Table 1) and
``figures`` (:data:`FIGURE_GAMMAS`)."""

APERTURES: tuple[float, ...] = (2.0, 2.25, 2.5, 2.75)
"""The opening widths D of the paper's Table 1, in diameters."""

SCENE: Scene = Scene()
"""The paper's box: "a rectangular box of width 24.78 d", a flat base, two walls."""

WIDTH: float = SCENE.width
"""The width of the paper's box, in diameters."""

PROTOCOL: Protocol = Protocol.paper()
"""The paper's protocol: 1500 disks, 10^3 taps of equilibration, 5 × 10^3 of production,
a packing saved every 10 taps (500 per Γ)."""


def gammas(values: Iterable[str | float]) -> tuple[float, ...]:
    """The Γ list of ``granjam reproduce --gammas``: numbers, or the name of a set
    (:data:`GAMMA_SETS`) standing for its values, in the order given.

    Raises
    ------
    ValueError
        For a word that is neither a number nor a set's name (naming it and the sets).
    """
    out: list[float] = []
    for value in values:
        if isinstance(value, str) and value.strip().lower() in GAMMA_SETS:
            out.extend(GAMMA_SETS[value.strip().lower()])
            continue
        try:
            out.append(float(value))
        except (TypeError, ValueError):
            raise ValueError(
                f"--gammas takes numbers or the name of a set {tuple(GAMMA_SETS)}, got {value!r}"
            ) from None
    return tuple(out)


def _table1_text() -> pd.DataFrame:
    with resources.files("granjam").joinpath("data/unac2012_table1.csv").open() as f:
        return pd.read_csv(f, comment="#", dtype=str)


def table1() -> pd.DataFrame:
    """The paper's Table 1 in long form (``gamma``, ``phi``, ``D``, ``s``), from the copy
    shipped in the package (``granjam/data/unac2012_table1.csv``)."""
    wide = _table1_text().astype(float)
    long = wide.melt(id_vars=["phi", "gamma"], var_name="col", value_name="s")
    long["D"] = long["col"].str.replace("s_D", "").astype(float)
    return long.drop(columns="col")


def _resolution(text: str) -> float:
    """The unit of the last printed digit of a number: 1 for "7", 0.1 for "7.2",
    0.0001 for "0.8425"."""
    _, _, decimals = text.strip().partition(".")
    return 10.0 ** -len(decimals)


def table1_cells() -> pd.DataFrame:
    """The paper's Table 1 cell by cell, in the paper's order (rows grouped by φ, D
    ascending): ``gamma``, ``phi``, ``phi_resolution``, ``D``, ``s``, ``s_resolution``;
    a resolution is the unit of the value's last printed digit (the paper gives no
    errors: a value is known to half of it)."""
    rows = []
    for _, row in _table1_text().iterrows():
        for col in (c for c in row.index if c.startswith("s_D")):
            rows.append(dict(
                gamma=float(row["gamma"]), phi=float(row["phi"]), phi_resolution=_resolution(row["phi"]),
                D=float(col[3:]), s=float(row[col]), s_resolution=_resolution(row[col]),
            ))  # fmt: skip
    return pd.DataFrame(rows)

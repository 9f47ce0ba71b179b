"""The opening the first layer of each silo of a lab study leaves at each of its openings
(``granjam.first_layer_opening``), from the silo itself, made again as the study makes
it, and cached in ``<out>/start_gaps.csv``: the lab's sequence studies
(``lab/ps_study.py``, ``lab/steady_flow.py``) rank a silo's flow with it."""

from __future__ import annotations

from collections.abc import Callable, Iterable
from pathlib import Path

import pandas as pd


def start_gaps(
    out: Path, silos: Iterable[int], make_silo: Callable[[int], object], openings: Iterable[float], recipe: str
):
    """One row per silo and opening D (``silo``, ``D``, ``gap``, ``recipe``) for
    ``silos``: the cached ones read, the others made with ``make_silo(j)`` (its packing,
    or a tuple whose first item is) and added to the cache. ``recipe`` names how the
    study makes its silos (N, width, taps): a cache written under another is refused,
    so that a changed silo never reads the old one's gaps."""
    import granjam

    path = out / "start_gaps.csv"
    known = pd.read_csv(path) if path.exists() else pd.DataFrame(columns=["silo", "D", "gap", "recipe"])
    if len(known) and (known.get("recipe") != recipe).any():
        raise ValueError(f"{path} was written for other silos than {recipe!r}: delete it to make it again")
    rows = []
    for j in silos:
        if (known["silo"] == j).any():
            continue
        made = make_silo(j)
        p = made[0] if isinstance(made, tuple) else made
        rows += [{"silo": j, "D": d, "gap": granjam.first_layer_opening(p, d).gap, "recipe": recipe} for d in openings]
    if rows:
        known = pd.concat([known, pd.DataFrame(rows)], ignore_index=True)
        known.to_csv(path, index=False)
    return known

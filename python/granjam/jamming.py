"""The paper's protocol as an ensemble: steady-state packings at a tap intensity and one
discharge of each through each opening (:func:`jamming`), and the mean avalanche size
with its block error (:func:`mean_avalanche`). Composed of :mod:`granjam.tapping` and
:mod:`granjam.discharging`, which do not know of each other."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np
import pandas as pd

from ._checks import as_seed
from .discharging import discharges
from .model import Model, as_model
from .paper import APERTURES
from .protocol import Protocol
from .scene import Opening, Scene
from .stats import block_sem
from .tapping import Ensemble, steady_state

__all__ = ["jamming", "mean_avalanche"]


def jamming(
    gamma: float | None = None,
    apertures: Iterable[float | Opening] = APERTURES,
    protocol: Protocol | None = None,
    scene: Scene | float | None = None,
    model: Model | None = None,
    *,
    ensemble: Ensemble | None = None,
    center: float | None = None,
    seed: int | None = None,
    threads: int | None = None,
    **protocol_fields: Any,
) -> pd.DataFrame:
    """Steady-state packings at tap intensity ``gamma`` and one discharge per packing per
    opening (the paper's protocol).

    Parameters
    ----------
    gamma : float
        Tap intensity of the steady state (ignored with ``ensemble``).
    apertures : iterable of float or Opening
        Opening widths D (default: the paper's 2.0, 2.25, 2.5 and 2.75), centred at
        ``center``, or :class:`granjam.Opening` values.
    protocol, scene : Protocol, Scene, optional
        The steady state, as in :func:`granjam.steady_state` (ignored with ``ensemble``).
    model : Model, optional
        The rules; discharges run at its :attr:`Model.discharge_step`. Default:
        ``ensemble.model`` with an ensemble, else ``Model()``.
    ensemble : Ensemble, optional
        Discharge the packings of this ensemble instead of running a new one.
    center : float, optional
        Centre of the openings given as widths (default: the middle of the base).
    seed : int, optional
        Seed of the discharges' streams (default: the protocol's seed, which also seeds
        the chains; with ``ensemble``, its protocol's).
    threads : int, optional
        Threads of the steady state and the discharges.
    **protocol_fields
        Shorthand for fields of the protocol (and ``width=`` for the scene), as in
        :func:`granjam.steady_state`.

    Returns
    -------
    pandas.DataFrame
        One row per discharge: ``gamma``, ``D``, ``packing``, ``replica``, ``tap``,
        ``seed``, ``s``, ``jammed``, ``k``, ``span``, ``moves``, ``discharge_delta``.
    """
    if ensemble is None:
        if seed is not None:
            protocol_fields = {**protocol_fields, "seed": seed}
        ensemble = steady_state(gamma, protocol, scene, as_model(model), threads=threads, **protocol_fields)
    elif not isinstance(ensemble, Ensemble):
        raise TypeError(f"ensemble must be an Ensemble, got {type(ensemble).__name__}")
    elif protocol is not None or scene is not None or protocol_fields:
        raise ValueError("with ensemble=, the protocol and scene are the ensemble's; give neither")
    model = ensemble.model if model is None else as_model(model)
    seed = ensemble.protocol.seed if seed is None else as_seed(seed)
    table = discharges(ensemble.packings, apertures, center, model, seed, threads=threads)
    table = table.join(ensemble.saved, on="packing")
    table.insert(0, "gamma", ensemble.gamma)
    table.insert(len(table.columns) - 1, "seed", seed)
    table["discharge_delta"] = model.discharge_step
    return table


def mean_avalanche(table: pd.DataFrame, by: Sequence[str] = ("gamma", "D"), block: int = 1) -> pd.DataFrame:
    """⟨s⟩ with its standard error, the number of discharges and the fraction that
    jammed, grouped by ``by``.

    ``block=1`` treats the discharges as independent. Packings saved in succession from
    one chain are correlated; with the ``replica`` and ``tap`` columns of
    :func:`jamming`, ``block=b`` takes the error from means of ``b`` successive packings
    of each replica (:func:`granjam.block_sem`).
    """
    rows = []
    for key, g in table.groupby(list(by)):
        key = key if isinstance(key, tuple) else (key,)
        sem = (
            block_sem(g, "s", block) if block > 1 else (g["s"].std(ddof=1) / np.sqrt(len(g)) if len(g) > 1 else np.nan)
        )
        rows.append(
            {
                **dict(zip(by, key)),
                "s_mean": g["s"].mean(),
                "s_sem": sem,
                "discharges": len(g),
                "jam_fraction": g["jammed"].mean(),
            }
        )
    return pd.DataFrame(rows)

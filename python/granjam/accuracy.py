"""Named accuracy levels: the step δ to use for a given tolerance.

Every function that takes ``delta`` also takes one of these names. The levels come
from the trade study in ``docs/performance.md`` ("The speed/accuracy trade"), which
measured φ, the arch statistics and ⟨s⟩ at D = 2.5 against δ at Γ = 0.316, 0.447 and
1.0 and extrapolated them to δ → 0.
"""

from __future__ import annotations

__all__ = ["ACCURACY_LEVELS", "delta_for"]

ACCURACY_LEVELS: dict[str, float] = {
    "draft": 0.05,
    "standard": 0.02,
    "paper": 0.0062,
    "fine": 0.003,
}
"""δ for each named level, coarsest first (see :func:`delta_for` for what each buys)."""


def delta_for(accuracy: str) -> float:
    """The step δ of a named accuracy level.

    Parameters
    ----------
    accuracy : {"draft", "standard", "paper", "fine"}
        ``"draft"`` (δ = 0.05): exploratory runs, about 3 times cheaper per tap than
        ``"paper"``; φ is low by up to 0.004 in the disordered regime and arches per
        particle high by about 3 %. ``"standard"`` (δ = 0.02): φ and the arch
        statistics within their statistical errors of δ → 0 in the disordered regime,
        about twice as cheap as ``"paper"``. ``"paper"`` (δ = 0.0062): the paper's step.
        ``"fine"`` (δ = 0.003): a check that a result does not depend on δ.

    Returns
    -------
    float
    """
    if not isinstance(accuracy, str):
        raise TypeError(f"accuracy must be a level name, got {type(accuracy).__name__}")
    try:
        return ACCURACY_LEVELS[accuracy]
    except KeyError:
        raise ValueError(f"accuracy must be one of {tuple(ACCURACY_LEVELS)}, got {accuracy!r}") from None

"""Named accuracy levels: the step δ to use for a given tolerance.

Every function that takes ``delta`` also takes one of these names. The levels come
from the trade study in ``docs/notebook/performance.md`` ("The speed/accuracy trade"), which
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
        Measured with the fast kernel at N = 1500 against the δ → 0 extrapolation
        (``docs/notebook/performance.md``, "The speed/accuracy trade"):

        - ``"draft"`` (δ = 0.05): exploring the disordered regime only (Γ ≳ 0.7): φ
          low by 0.003 and arches per particle 4 % high at Γ = 1.0; at Γ ≤ 0.45 the
          packings do not order. A tap costs 0.6× and a discharge about 0.1× of
          ``"paper"``.
        - ``"standard"`` (δ = 0.02): the disordered regime: φ low by 0.0016, arches 2 %
          high at Γ = 1.0; at Γ = 0.447 ordering is partly lost. Tap 0.6×, discharge
          about 0.2×. As the discharge step alone (``Model(discharge_delta=...)``) on
          the same packings: ⟨s⟩ 0.7–1.2 (12–17 %) low on ordered packings (Γ ≤ 0.274),
          unchanged within its errors on disordered ones (Γ ≥ 0.447), paired over 500
          packings per point (``docs/notebook/rules-study.md``, "Table 1 in full").
        - ``"paper"`` (δ = 0.0062, the default): the paper's step; use it in the
          ordered regime. At Γ = 1.0 φ low by about 0.001 (−0.0014 in the step-length
          scan, −0.0005 ± 0.0004 in the later δ → 0 gate) and arches per particle
          0.7–1.4 % high. At Γ = 0.316 φ is unbiased (−0.0003 ± 0.0004) but arches per
          particle are 3–4.5 % high (0.1853 against 0.1795 at δ = 0.0015 and
          0.1773 ± 0.0008 on a straight line to δ → 0) and every n(k) with them: measure
          arches there at ``"fine"`` (0.1794, the value at δ = 0.0015) or check them
          against it (``docs/notebook/delta-limit.md``, "The box at Γ = 0.316").
        - ``"fine"`` (δ = 0.003): checking that a result does not depend on δ; φ within
          0.0005 of δ → 0 at Γ = 1.0. Tap 1.6×, discharge about 2×.

        The levels hold for either kernel (``Model(kernel=...)``): at Γ = 1.0 the plain
        and the fast kernel agree at every δ from 0.05 to 0.003 (φ within 0.0007), and
        a plain tap costs 3.5× a fast one at δ = 0.05, 14× at 0.0062 and 18× at 0.003; a
        discharge costs the same with either. In the ordered regime (Γ ≲ 0.45) the
        chains spread more: 8 chains at Γ = 0.447 and δ = 0.0062 see no difference
        between the kernels at the level of 0.004 in φ (``docs/notebook/performance.md``, "Both
        kernels over δ").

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

"""The protocol: how a steady-state run taps, saves and seeds, as one frozen value.

A :class:`Protocol` is the second value of a job, beside the :class:`granjam.Model`
(the rules) and the :class:`granjam.Scene` (the box and its openings). It is validated
once, when it is made (the rules of a valid protocol live in the core, ``rust/protocol.rs``,
as the model's do); it can be compared, hashed (:attr:`Protocol.key`), saved and read back
(dict, TOML, JSON), and it crosses into the core as one value. ``Protocol()`` is the
paper's protocol; :meth:`Protocol.scale` names the reduced ones.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import _core
from ._checks import as_count, as_real, as_seed
from ._value import FrozenValue
from .sizes import Bidisperse, as_sizes, sizes_from_dict

__all__ = ["Protocol", "SCALES", "as_protocol", "protocol_with"]

_DEFAULTS: dict[str, Any] = _core.default_protocol()


@dataclass(frozen=True)
class Protocol(FrozenValue):
    """How a steady-state run taps and saves (the defaults are the paper's protocol).

    Each of ``replicas`` chains starts from its own random placement (at area fraction
    ``initial_packing``), is deposited, tapped ``equilibration_taps`` times, then
    ``production_taps`` times with every ``save_every``-th packing saved. Replica ``r``
    draws from stream ``r`` of ``seed``, so the results do not depend on the threads.
    An unknown field or a bad value raises ValueError (TypeError for a wrong type)
    naming the field.

    Parameters
    ----------
    n : int
        Disks (the paper: 1500).
    equilibration_taps : int
        Taps before saving starts (the paper: 1000).
    production_taps : int
        Taps of production, >= 1 (the paper: 5000).
    save_every : int
        Save every this many production taps, in [1, production_taps] (the paper: 10).
    replicas : int
        Independent chains, >= 1.
    seed : int
        Seed of the chains' random streams, in [0, 2**64); a run's discharges draw from
        it too.
    initial_packing : float
        Area fraction of each chain's starting placement, in (0, 0.5].
    margin : float
        Margin of the bulk window of φ (:func:`granjam.bulk_window`), in diameters.
    sizes : Bidisperse or sequence of float, optional
        The disks' diameters: a :class:`granjam.Bidisperse` mixture, or ``n`` diameters
        (kept as a tuple); ``None`` (the default) for the paper's equal disks of diameter
        1. Each chain starts from a placement of these disks (:func:`granjam.random_initial`,
        largest first), every tap keeps each disk's radius, and φ counts the exact areas
        π r_i² (``docs/reference/model.md``, "Disks of several sizes"). Left out of
        :meth:`to_dict` when ``None``, so the protocols and studies recorded before sizes
        existed keep their keys.
    """

    n: int = _DEFAULTS["n"]
    equilibration_taps: int = _DEFAULTS["equilibration_taps"]
    production_taps: int = _DEFAULTS["production_taps"]
    save_every: int = _DEFAULTS["save_every"]
    replicas: int = _DEFAULTS["replicas"]
    seed: int = _DEFAULTS["seed"]
    initial_packing: float = _DEFAULTS["initial_packing"]
    margin: float = _DEFAULTS["margin"]
    sizes: Bidisperse | tuple[float, ...] | None = None

    WHAT = "protocol"

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        # Types here; the ranges and relations (save_every <= production_taps, ...) in
        # the core, the one place they are checked.
        for name in ("n", "equilibration_taps", "production_taps", "save_every", "replicas"):
            set_(self, name, as_count(getattr(self, name), name))
        set_(self, "seed", as_seed(self.seed))
        for name in ("initial_packing", "margin"):
            set_(self, name, as_real(getattr(self, name), name))
        for name in ("equilibration_taps", "production_taps", "save_every", "replicas"):
            if getattr(self, name) >= 2**32:
                raise ValueError(f"{name} must be < 2**32, got {getattr(self, name)}")
        _core.check_protocol(self.core_dict())
        set_(self, "sizes", as_sizes(self.sizes, self.n))

    # -- plain values ---------------------------------------------------------------

    def to_dict(self) -> dict[str, Any]:
        """The fields as plain values; ``sizes`` only when set (a :class:`Bidisperse` as
        ``{"ratio", "fraction"}``, diameters as a list), so that a protocol of equal
        disks has the dict, hence the key, it had before sizes existed."""
        out = {name: getattr(self, name) for name in self.field_names() if name != "sizes"}
        if isinstance(self.sizes, Bidisperse):
            out["sizes"] = {"ratio": self.sizes.ratio, "fraction": self.sizes.fraction}
        elif self.sizes is not None:
            out["sizes"] = list(self.sizes)
        return out

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Protocol:
        """A protocol from :meth:`to_dict`'s mapping; missing fields take their defaults."""
        if isinstance(data, Mapping) and "sizes" in data:
            data = {**data, "sizes": sizes_from_dict(data["sizes"])}
        return super().from_dict(data)

    def core_dict(self) -> dict[str, Any]:
        """The fields the core's protocol has (all but ``sizes``, which reach the core as
        the chains' radii, :attr:`radii`)."""
        return {name: getattr(self, name) for name in self.field_names() if name != "sizes"}

    @property
    def radii(self) -> np.ndarray | None:
        """The disks' radii (half the diameters :attr:`sizes` gives the ``n`` disks), or
        ``None`` for equal disks of diameter 1."""
        if self.sizes is None:
            return None
        d = self.sizes.diameters(self.n) if isinstance(self.sizes, Bidisperse) else np.asarray(self.sizes)
        return 0.5 * np.array(d, dtype=np.float64)

    # -- copies and scales --------------------------------------------------------

    @classmethod
    def paper(cls) -> Protocol:
        """The paper's protocol: 1500 disks, 1000 + 5000 taps, every 10th saved (500
        packings), one chain (the defaults)."""
        return cls()

    @classmethod
    def scale(cls, name: str) -> Protocol:
        """A named protocol (:data:`SCALES`): ``"paper"`` or ``"quick"``."""
        return cls.named(SCALES, name, "scale")

    # -- what it makes ------------------------------------------------------------

    @property
    def total_taps(self) -> int:
        """Taps of a chain after its initial deposit."""
        return self.equilibration_taps + self.production_taps

    @property
    def saves_per_replica(self) -> int:
        """Packings each chain saves."""
        return self.production_taps // self.save_every

    @property
    def packings(self) -> int:
        """Packings the run saves, over all chains."""
        return self.replicas * self.saves_per_replica

    def phase(self, tap: int) -> str:
        """``"initial"`` (tap 0), ``"equilibration"`` or ``"production"``."""
        return "initial" if tap == 0 else "equilibration" if tap <= self.equilibration_taps else "production"

    def __repr__(self) -> str:
        changed = [f"{n}={getattr(self, n)!r}" for n in self.field_names() if getattr(self, n) != _DEFAULTS.get(n)]
        return f"Protocol({', '.join(changed)})"


SCALES: dict[str, Protocol] = {
    # The paper's protocol: 1000 + 5000 taps, a packing every 10 (500 per Γ).
    "paper": Protocol(),
    # Every Γ of Table 1 within ten minutes on two cores: 2 chains of 80 + 120 taps, a
    # packing every 4 (60 packings per Γ). Reduced: the ordered plateau is not reached
    # at the lowest Γ and the errors are large; the report says so. (A quick study
    # also discharges at the draft step: granjam.study.SCALE_MODELS.)
    "quick": Protocol(equilibration_taps=80, production_taps=120, save_every=4, replicas=2),
}
"""The named protocols (``granjam reproduce --scale``; explicit options override them)."""


def as_protocol(protocol: object) -> Protocol:
    """``protocol``, or the paper's :class:`Protocol` for ``None``; anything else is a
    TypeError."""
    if protocol is None:
        return SCALES["paper"]
    if not isinstance(protocol, Protocol):
        raise TypeError(f"protocol must be a granjam.Protocol, got {type(protocol).__name__}")
    return protocol


def protocol_with(protocol: object, fields: Mapping[str, Any]) -> Protocol:
    """``protocol`` (default: the paper's) with the keyword shorthand ``fields``
    (``n=``, ``production_taps=``, ...) on top: the one place a protocol is built from
    keywords."""
    protocol = as_protocol(protocol)
    return protocol.replace(**fields) if fields else protocol

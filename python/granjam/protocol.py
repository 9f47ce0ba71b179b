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

from . import _core
from ._checks import as_count, as_real, as_seed
from ._value import FrozenValue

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
    """

    n: int = _DEFAULTS["n"]
    equilibration_taps: int = _DEFAULTS["equilibration_taps"]
    production_taps: int = _DEFAULTS["production_taps"]
    save_every: int = _DEFAULTS["save_every"]
    replicas: int = _DEFAULTS["replicas"]
    seed: int = _DEFAULTS["seed"]
    initial_packing: float = _DEFAULTS["initial_packing"]
    margin: float = _DEFAULTS["margin"]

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
        _core.check_protocol(self.to_dict())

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
        changed = [f"{n}={getattr(self, n)!r}" for n in self.field_names() if getattr(self, n) != _DEFAULTS[n]]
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

"""What a study is: a model, a tapping protocol per Γ, the openings, the seeds, and how
the work is cut into units. Two runs of equal specs give equal results, bit for bit."""

from __future__ import annotations

import dataclasses
import hashlib
import json
from dataclasses import dataclass, field
from typing import Any

from .._checks import as_count, as_real, as_seed, as_width
from ..discharging import PAPER_APERTURES
from ..model import Model, as_model

__all__ = ["SCALES", "StudySpec", "PAPER_GAMMAS"]

PAPER_GAMMAS = (0.173, 0.224, 0.274, 0.316, 0.447, 0.548, 1.0, 1.414)
"""The Γ of the paper's Table 1."""

SCALES: dict[str, dict[str, Any]] = {
    # The paper's protocol: 1000 + 5000 taps, a packing every 10 (500 per Γ), one
    # discharge per packing and opening.
    "paper": dict(equilibration_taps=1000, production_taps=5000, save_every=10, replicas=1),
    # Every Γ of Table 1 within ten minutes on two cores: 2 chains of 80 + 120 taps, a
    # packing every 4 (60 packings per Γ), discharges at the draft step. Reduced: the
    # ordered plateau is not reached at the lowest Γ and the errors are large; the
    # report says so.
    "quick": dict(equilibration_taps=80, production_taps=120, save_every=4, replicas=2, discharge_delta="draft"),
}
"""Named protocols for ``granjam reproduce --scale``: explicit options override them."""


@dataclass(frozen=True)
class StudySpec:
    """A study: the model, the scene, the protocol at each Γ, the openings and seeds, and
    the size of its units of work.

    Every Γ runs ``replicas`` chains of ``equilibration_taps + production_taps`` taps
    from stream ``r`` of ``seed`` (as :func:`granjam.steady_state`), saving every
    ``save_every``-th production packing, and discharges each saved packing once
    through each opening with ``seed`` (as :func:`granjam.jamming`). The work is cut
    into chain segments of ``segment_taps`` taps and batches of ``discharge_batch``
    packings; the cut changes nothing in the results.
    """

    model: Model = field(default_factory=Model)
    gammas: tuple[float, ...] = PAPER_GAMMAS
    apertures: tuple[float, ...] = PAPER_APERTURES
    n: int = 1500
    width: float = 24.78
    equilibration_taps: int = 1000
    production_taps: int = 5000
    save_every: int = 10
    replicas: int = 1
    seed: int = 0
    initial_packing: float = 0.35
    margin: float = 2.0
    segment_taps: int = 100
    discharge_batch: int = 50
    scale: str = "custom"

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "model", as_model(self.model))
        gammas = tuple(as_real(g, "gamma") for g in self.gammas)
        if not gammas or min(gammas) <= 0 or len(set(gammas)) != len(gammas):
            raise ValueError(f"gammas must be distinct numbers > 0, got {gammas}")
        set_(self, "gammas", gammas)
        apertures = tuple(as_real(d, "aperture") for d in self.apertures)
        if not apertures or min(apertures) <= 0:
            raise ValueError(f"apertures must be numbers > 0, got {apertures}")
        set_(self, "apertures", apertures)
        set_(self, "n", as_count(self.n, "n", minimum=1))
        set_(self, "width", as_width(self.width))
        set_(self, "equilibration_taps", as_count(self.equilibration_taps, "equilibration_taps"))
        set_(self, "production_taps", as_count(self.production_taps, "production_taps", minimum=1))
        set_(self, "save_every", as_count(self.save_every, "save_every", minimum=1))
        if self.save_every > self.production_taps:
            raise ValueError(f"save_every ({self.save_every}) is larger than production_taps ({self.production_taps})")
        set_(self, "replicas", as_count(self.replicas, "replicas", minimum=1))
        set_(self, "seed", as_seed(self.seed))
        set_(self, "initial_packing", as_real(self.initial_packing, "initial_packing"))
        set_(self, "margin", as_real(self.margin, "margin"))
        set_(self, "segment_taps", as_count(self.segment_taps, "segment_taps", minimum=1))
        set_(self, "discharge_batch", as_count(self.discharge_batch, "discharge_batch", minimum=1))
        if not isinstance(self.scale, str):
            raise TypeError(f"scale must be a string, got {type(self.scale).__name__}")

    @classmethod
    def at_scale(cls, scale: str, **overrides: Any) -> StudySpec:
        """The named protocol ``scale`` (:data:`SCALES`) with ``overrides`` on top; a
        ``discharge_delta`` in the scale goes to the model unless the model sets one."""
        if scale not in SCALES:
            raise ValueError(f"scale must be one of {tuple(SCALES)}, got {scale!r}")
        base = dict(SCALES[scale])
        discharge_delta = base.pop("discharge_delta", None)
        options = {**base, **{k: v for k, v in overrides.items() if v is not None}}
        model = as_model(options.pop("model", None))
        if discharge_delta is not None and model.discharge_delta is None:
            model = model.replace(discharge_delta=discharge_delta)
        return cls(model=model, scale=scale, **options)

    # -- the work ----------------------------------------------------------------

    @property
    def total_taps(self) -> int:
        return self.equilibration_taps + self.production_taps

    @property
    def saves_per_replica(self) -> int:
        return self.production_taps // self.save_every

    @property
    def packings_per_gamma(self) -> int:
        return self.replicas * self.saves_per_replica

    def segments(self) -> list[tuple[int, int]]:
        """The chain segments as ``(first tap, last tap)``: tap 0 (the initial deposit)
        belongs to the first."""
        bounds = list(range(0, self.total_taps, self.segment_taps)) + [self.total_taps]
        return [(a if a == 0 else a + 1, b) for a, b in zip(bounds, bounds[1:])]

    def batches(self) -> list[tuple[int, int]]:
        """The discharge batches as ``[first packing, last packing + 1)`` of a Γ."""
        p = self.packings_per_gamma
        return [(a, min(a + self.discharge_batch, p)) for a in range(0, p, self.discharge_batch)]

    def units(self) -> int:
        """Units of work: every segment of every chain and every discharge batch."""
        return len(self.gammas) * (self.replicas * len(self.segments()) + len(self.batches()))

    def protocol(self, gamma: float):
        """The :class:`granjam.SteadyStateProtocol` of one Γ."""
        from ..tapping import SteadyStateProtocol

        return SteadyStateProtocol(
            gamma=gamma, amplitude=1.0 + gamma * gamma, n=self.n, width=self.width,
            equilibration_taps=self.equilibration_taps, production_taps=self.production_taps,
            save_every=self.save_every, replicas=self.replicas, seed=self.seed,
            initial_packing=self.initial_packing, margin=self.margin,
        )  # fmt: skip

    # -- identity ----------------------------------------------------------------

    def to_dict(self) -> dict[str, Any]:
        out = dataclasses.asdict(self)
        out["model"] = self.model.to_dict()
        out["gammas"], out["apertures"] = list(self.gammas), list(self.apertures)
        return out

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> StudySpec:
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = set(data) - known
        if unknown:
            raise ValueError(f"unknown study field(s) {sorted(unknown)}")
        data = dict(data)
        data["model"] = Model.from_dict(data.get("model", {}))
        data["gammas"], data["apertures"] = tuple(data["gammas"]), tuple(data["apertures"])
        return cls(**data)

    @property
    def key(self) -> str:
        """A stable hash of the spec (canonical JSON)."""
        data = self.to_dict()
        data["model"] = self.model.canonical()
        text = json.dumps(data, sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def differences(self, other: StudySpec) -> list[str]:
        """``field: this != other`` for every field that differs (the model field by field)."""
        a, b = self.to_dict(), other.to_dict()
        out = []
        for name in a:
            if name == "model":
                out += [
                    f"model.{k}: {a['model'][k]!r} != {b['model'][k]!r}"
                    for k in a["model"]
                    if a["model"][k] != b["model"][k]
                ]
            elif a[name] != b[name]:
                out.append(f"{name}: {a[name]!r} != {b[name]!r}")
        return out

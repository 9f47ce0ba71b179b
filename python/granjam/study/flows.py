"""Flows as an item of a study (issue 32): sequences of avalanches (:func:`granjam.flow`)
started from a study's saved packings, per Γ and per opening, stored segment by segment.

A study with ``flows=FlowSpec(...)`` runs, after each Γ's chains and discharges, one
sequence from every ``every``-th saved packing of the Γ (indices 0, ``every``,
2 ``every``, ... of the Γ's set) through each of the study's openings (items), of
``avalanches`` avalanches. A sequence is cut into segments of ``segment`` avalanches,
each a unit of work: its avalanches (a Parquet file ``avalanches/<unit>.parquet``) and
where the flow stands after it (``flows/<unit>.npz``: the silo, its disks' labels, the
avalanches done, the disks out, whether the last avalanche jammed), from which the next
segment goes on bit for bit, as :meth:`granjam.Flow.resume` does. The cut changes
nothing in the avalanches. A sequence with a stop in disks out (``disks``; required
with ``refill="continuous"``) that reaches it, or a silo not refilled that runs out,
leaves the segments after it empty (their files and checkpoints say so).

The seed of each sequence (:func:`sequence_seed`) is drawn from the study's seed by the
identity of what the sequence is (its Γ, its packing's index, its openings' widths and
centres), never by the order of the work, so that it is the same on any machine and any
number of threads or workers.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any

from .._checks import as_count, as_real
from ..flowing import BLAST_RADIUS, REFILL_RULES, REMOVE_CHOICES, UNJAM_RULES, _choice
from ..reference.rng import Rng, _bits, stream_key
from ..scene import Opening

__all__ = ["FlowSpec", "sequence_seed"]

_SEQUENCE = int.from_bytes(b"flowseq\0", "little")
"""The first word of the key of a sequence's seed stream: no other stream of granjam
starts with it (``granjam.reference.rng.stream_key``)."""


def sequence_seed(seed: int, gamma: float, packing: int, item: Opening | tuple[Opening, ...]) -> int:
    """The seed of the flow sequence of a study of seed ``seed`` from packing ``packing``
    (its index in the Γ's set) of Γ ``gamma`` through ``item`` (an opening, or the
    openings opened at once): the first draw of stream ``stream_key([FLOWSEQ, bits(Γ),
    packing, bits(width_0), bits(centre_0), ...])`` of ``seed``, shifted right one bit
    (so that it fits the int64 ``seed`` column of the avalanches table). By identity:
    not the order of the study's Γ or openings, nor how the work is cut or run."""
    group = (item,) if isinstance(item, Opening) else tuple(item)
    words = [_SEQUENCE, _bits(gamma), int(packing)]
    for o in group:
        words += [_bits(o.width), _bits(o.center)]
    return Rng.stream(seed, stream_key(words)).next_u64() >> 1


@dataclass(frozen=True, init=False)
class FlowSpec:
    """The flow sequences of a study (:class:`granjam.StudySpec`'s ``flows``): which
    saved packings start one, and the arguments of :func:`granjam.flow` each runs with.

    Parameters
    ----------
    avalanches : int
        Avalanches per sequence (>= 1).
    disks : int, optional
        Stop each sequence once this many disks are out (>= 1; the avalanche that
        reaches it ends first, and under refill = "continuous" the openings close at it,
        the avalanche ending "stopped"). Required with refill = "continuous", whose silo
        may never jam at a wide opening; default: no stop but ``avalanches``. A sequence
        that stops before its last segment leaves the segments after it empty, their
        files saying so. Recorded in the spec only when set.
    every : int
        Every ``every``-th saved packing of each Γ starts a sequence through each of the
        study's openings: packing indices 0, every, 2 every, ... of the Γ's set (>= 1;
        1: every packing).
    segment : int
        Avalanches per stored segment (a unit of work, ending in a checkpoint of the
        flow; >= 1; default: the whole sequence in one). It changes nothing in the
        avalanches.
    unjam : str
        How a jam is broken (granjam.flow): "remove", "blast" or "tap".
    refill : str
        What is done with the disks out: "recirculate" (put back above the free surface
        between avalanches), "continuous" (put back the moment each leaves, while the
        silo flows; needs ``disks``) or "none" (a silo that empties).
    remove : str
        With unjam = "remove", which disks are taken out: "over_opening", "lowest" or
        "arch".
    blast_radius : float
        With unjam = "blast", the region, in diameters, of the air jet around the
        keystone (> 0; default ``BLAST_RADIUS``).
    blast_strength : float
        With unjam = "blast", the probability that the jet lifts each disk of the region,
        in (0, 1].
    gamma : float
        With unjam = "tap", the tap's Γ (> 0).
    """

    avalanches: int
    disks: int | None
    every: int
    segment: int
    unjam: str
    refill: str
    remove: str
    blast_radius: float
    blast_strength: float
    gamma: float

    def __init__(
        self,
        avalanches: int,
        every: int = 1,
        segment: int | None = None,
        unjam: str = "remove",
        refill: str = "recirculate",
        remove: str = "over_opening",
        blast_radius: float | None = None,
        blast_strength: float = 1.0,
        gamma: float = 1.0,
        disks: int | None = None,
    ) -> None:
        set_ = object.__setattr__
        avalanches = as_count(avalanches, "flows.avalanches", minimum=1)
        set_(self, "avalanches", avalanches)
        set_(self, "disks", None if disks is None else as_count(disks, "flows.disks", minimum=1))
        set_(self, "every", as_count(every, "flows.every", minimum=1))
        set_(self, "segment", avalanches if segment is None else as_count(segment, "flows.segment", minimum=1))
        set_(self, "unjam", _choice(unjam, "flows.unjam", UNJAM_RULES))
        set_(self, "refill", _choice(refill, "flows.refill", REFILL_RULES))
        if self.refill == "continuous" and self.disks is None:
            raise ValueError(
                'flows.disks is required with flows.refill = "continuous": a silo refilled while it flows may never '
                "jam at a wide opening; its sequences stop (the openings close) once that many disks are out"
            )
        set_(self, "remove", _choice(remove, "flows.remove", REMOVE_CHOICES))
        # The default radius is written as its value, so that the spec (and its key)
        # says the region the sequences ran with.
        radius = BLAST_RADIUS if blast_radius is None else as_real(blast_radius, "flows.blast_radius")
        if radius <= 0:
            raise ValueError(f"flows.blast_radius must be > 0, got {radius}")
        set_(self, "blast_radius", radius)
        strength = as_real(blast_strength, "flows.blast_strength")
        if not 0 < strength <= 1:
            raise ValueError(f"flows.blast_strength must be in (0, 1], got {strength}")
        set_(self, "blast_strength", strength)
        gamma = as_real(gamma, "flows.gamma")
        if gamma <= 0:
            raise ValueError(f"flows.gamma must be > 0, got {gamma}")
        set_(self, "gamma", gamma)

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        return tuple(f.name for f in fields(cls))

    def to_dict(self) -> dict[str, Any]:
        """The flows as plain values, every field (the defaults too) but ``disks``, which
        is there only when set: so every spec recorded before it keeps its dict and key."""
        out = {name: getattr(self, name) for name in self.field_names()}
        if out["disks"] is None:
            del out["disks"]
        return out

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> FlowSpec:
        """Flows from :meth:`to_dict`'s mapping; an unknown field is a ValueError naming it."""
        if not isinstance(data, Mapping):
            raise TypeError(f"flows are read from a mapping, got {type(data).__name__}")
        unknown = sorted(set(data) - set(cls.field_names()))
        if unknown:
            raise ValueError(f"unknown flows field(s) {unknown}; the fields are {list(cls.field_names())}")
        if "avalanches" not in data:
            raise ValueError("flows needs avalanches (the avalanches of each sequence)")
        return cls(**data)

    def replace(self, **changes: Any) -> FlowSpec:
        return FlowSpec(**{**self.to_dict(), **changes})

    @property
    def key(self) -> str:
        """A stable hash of the flows (canonical JSON of :meth:`to_dict`)."""
        text = json.dumps(self.to_dict(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def starts(self, packings: int) -> list[int]:
        """The indices of the packings (of a Γ's ``packings``) that start a sequence."""
        return list(range(0, packings, self.every))

    def segments(self) -> list[tuple[int, int]]:
        """The segments of a sequence as ``[first avalanche, last avalanche + 1)``."""
        n = self.avalanches
        return [(a, min(a + self.segment, n)) for a in range(0, n, self.segment)]

    def flow_arguments(self) -> dict[str, Any]:
        """The keyword arguments of :func:`granjam.flow` besides the opening, the model,
        the seed and ``avalanches`` (which a segment sets to its own end): the rules and
        the stop in disks out."""
        return {
            "unjam": self.unjam, "refill": self.refill, "remove": self.remove, "blast_radius": self.blast_radius,
            "blast_strength": self.blast_strength, "gamma": self.gamma, "disks": self.disks,
        }  # fmt: skip


def as_flows(value: object) -> FlowSpec | None:
    """``flows=`` of a study: None, a :class:`FlowSpec`, or its mapping."""
    if value is None or isinstance(value, FlowSpec):
        return value
    if isinstance(value, Mapping):
        return FlowSpec.from_dict(value)
    raise TypeError(f"flows must be a granjam.FlowSpec, a mapping of its fields or None, got {type(value).__name__}")

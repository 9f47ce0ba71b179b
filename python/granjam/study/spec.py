"""What a study is: the three values of a job (model, scene, protocol), the Γ list, the
openings, and how the work is cut into units. Two runs of equal specs give equal
results, bit for bit."""

from __future__ import annotations

import dataclasses
import hashlib
import json
import unicodedata
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

from .._checks import as_count, as_real
from ..model import Model, as_model
from ..paper import APERTURES, GAMMAS
from ..protocol import SCALES as PROTOCOL_SCALES
from ..protocol import Protocol, as_protocol
from ..records import as_streams
from ..scene import Opening, Scene, _as_opening, as_scene
from .flows import FlowSpec, as_flows

__all__ = ["PAPER_GAMMAS", "SCALES", "SCALE_MODELS", "StudySpec"]

PAPER_GAMMAS = GAMMAS
"""The Γ of the paper's Table 1 (:data:`granjam.paper.GAMMAS`)."""

SCALE_MODELS: dict[str, dict[str, Any]] = {
    "paper": {},
    # A quick study discharges at the draft step (unless the model sets its own).
    "quick": {"discharge_delta": "draft"},
}
"""What each named scale changes in the model, unless the model sets it."""

_SCALE_FIELDS = ("equilibration_taps", "production_taps", "save_every", "replicas")
SCALES: dict[str, dict[str, Any]] = {
    name: {**{k: getattr(protocol, k) for k in _SCALE_FIELDS}, **SCALE_MODELS[name]}
    for name, protocol in PROTOCOL_SCALES.items()
}
"""Named protocols for ``granjam reproduce --scale`` as keyword dicts (the protocol's
taps and replicas, and the model's discharge step): explicit options override them.
The protocols themselves: :data:`granjam.protocol.SCALES`."""

_PROTOCOL_FIELDS = tuple(f.name for f in dataclasses.fields(Protocol))

MAX_LABEL = 80
"""The longest label a study takes (its ``scale``): the report draws it in every
figure's stamp, one line of about 100 characters."""

# Control characters, format characters (bidirectional overrides), surrogates, private
# use, unassigned code points and line or paragraph separators: none of them is text a
# figure or a terminal shows as itself.
_NOT_TEXT = frozenset({"Cc", "Cf", "Cs", "Co", "Cn", "Zl", "Zp"})


def check_label(value: object, field: str) -> str:
    """``value`` if it is a label the report can show as it is: a string of 1 to
    :data:`MAX_LABEL` characters, none of them a control, format or separator character
    (a newline, a NUL, a bidirectional override). The check depends on the text alone,
    never on this machine's fonts, so a spec valid here is valid on every worker; a
    character the figures' font cannot draw is drawn as "?" in the figures' stamp and
    shown as itself in ``report.md`` and ``report.html``. The report draws and writes it as plain text, never as mathtext, Markdown or
    HTML (``$\\foo$`` is drawn as those five characters). Anything else is a TypeError or a
    ValueError naming ``field``, when the spec is made, before any work."""
    if not isinstance(value, str):
        raise TypeError(f"{field} must be a string, got {type(value).__name__}")
    if not value or len(value) > MAX_LABEL:
        shown = value if len(value) <= 40 else value[:40] + "..."
        raise ValueError(f"{field} must be a label of 1 to {MAX_LABEL} characters, got {len(value)}: {shown!r}")
    for i, char in enumerate(value):
        if unicodedata.category(char) in _NOT_TEXT:
            raise ValueError(
                f"{field} {value!r}: character {i} (U+{ord(char):04X}, {unicodedata.name(char, 'a control character')}) is not "
                "text a figure or a terminal shows as itself (a control, format or separator character)"
            )
    return value


def _as_item(item: object, scene: Scene) -> Opening | tuple[Opening, ...]:
    """One item of a study's openings, placed in ``scene`` and checked against it (the
    walls' feet, and a group's openings left to right without overlap), before any tap."""
    if isinstance(item, (tuple, list)):
        group = tuple(_as_opening(o).placed(scene.width) for o in item)
        if not group:
            raise ValueError("a group of openings must hold at least one opening")
        scene.with_openings(group)  # the core's checks: on the base, ordered, not overlapping
        return group[0] if len(group) == 1 else group
    opening = _as_opening(item).placed(scene.width)
    scene.with_opening(opening)
    return opening


def _item_width(item: Opening | tuple[Opening, ...]) -> float:
    if isinstance(item, Opening):
        return item.width
    widths = {o.width for o in item}
    return widths.pop() if len(widths) == 1 else float("nan")


def _item_dict(item: Opening | tuple[Opening, ...]) -> dict[str, Any] | list[dict[str, Any]]:
    return item.to_dict() if isinstance(item, Opening) else [o.to_dict() for o in item]


def _item_from(data: object) -> object:
    if isinstance(data, Mapping):
        return Opening(**data)
    if isinstance(data, (list, tuple)):
        return tuple(Opening(**o) if isinstance(o, Mapping) else o for o in data)
    return data


def item_label(item: Opening | tuple[Opening, ...]) -> str:
    """An item named as the discharges table names it: ``"D@centre"``, joined by ``"+"``
    for a group, left to right."""
    group = (item,) if isinstance(item, Opening) else item
    return "+".join(f"{o.width!r}@{o.center!r}" for o in group)


@dataclass(frozen=True, init=False)
class StudySpec:
    """A study: the model, the scene, the protocol run at each Γ, the openings, and the
    size of its units of work.

    Every Γ runs ``protocol.replicas`` chains (as :func:`granjam.steady_state`) and
    discharges each saved packing once through each opening with the protocol's seed
    (as :func:`granjam.jamming`). The work is cut into chain segments of
    ``segment_taps`` taps and batches of ``discharge_batch`` packings; the cut changes
    nothing in the results.

    Parameters
    ----------
    model : Model, optional
        The rules and steps (default ``Model()``; ``granjam model`` prints one alone).
    scene : Scene or float, optional
        The box (default: the paper's); its base stays closed in the chains.
    protocol : Protocol, optional
        The taps, saves, replicas and seed (default: the paper's); at least one disk
        (``n >= 1``: a study of no disks has nothing to discharge or report).
    gammas : iterable of float
        The tap intensities Γ = sqrt(A − 1), A the tap's expansion factor
        (dimensionless), distinct and > 0 (default: the paper's Table 1).
    openings : iterable of Opening, float or tuple of Opening
        The items each packing is discharged through, one at a time: widths D in
        diameters, placed in the middle of the base, openings with a centre, or groups of
        openings opened at once (a tuple or list of openings, left to right, not
        overlapping: one discharge through all of them, as ``granjam.discharges`` takes
        them; a group of one is that opening) (default: the scene's own openings when it
        has any, as a hopper has, each alone; else the paper's, D = 2 to 2.75).
        ``apertures=`` is accepted as a synonym.
    segment_taps, discharge_batch : int
        The size of the units of work: taps per chain segment (a checkpoint of the
        chain after each) and packings per discharge batch. They change nothing in the
        results.
    scale : str
        A label: the named scale the spec was made from when it has that scale's taps,
        saves and replicas (``"custom"`` otherwise: :attr:`described_scale`); 1 to
        ``MAX_LABEL`` characters of plain text (no control characters), which the report
        shows as they are.
    discharge_streams : {"by_identity", "by_index"}
        How the discharges pick their random streams (:data:`granjam.DISCHARGE_STREAMS`):
        by identity (the default), or by index as studies recorded before December 2026
        did. A recorded spec without the field is ``"by_index"`` (:meth:`from_dict`), so
        that those studies resume bit for bit, or are refused by name, never extended
        with discharges of the other scheme.
    flows : FlowSpec, optional
        Flow sequences (:func:`granjam.flow`) from the saved packings, per Γ and per
        opening (:class:`granjam.FlowSpec`: which packings start one, the unjam and refill
        rules, the avalanches of each and their stop in disks out); none by default. A
        spec without flows has the dict, TOML and key it had before flows existed.
    **fields
        Shorthand for protocol fields (``n=``, ``production_taps=``, ...) and ``width=``
        for the scene's width: they replace those of ``protocol`` and ``scene``.
    """

    model: Model
    scene: Scene
    protocol: Protocol
    gammas: tuple[float, ...]
    openings: tuple[Opening | tuple[Opening, ...], ...]
    segment_taps: int
    discharge_batch: int
    scale: str
    discharge_streams: str
    flows: FlowSpec | None

    def __init__(
        self,
        model: Model | None = None,
        scene: Scene | float | None = None,
        protocol: Protocol | None = None,
        gammas: Iterable[float] = GAMMAS,
        openings: Iterable[Opening | float] | None = None,
        segment_taps: int = 100,
        discharge_batch: int = 50,
        scale: str = "custom",
        discharge_streams: str = "by_identity",
        flows: FlowSpec | Mapping[str, Any] | None = None,
        *,
        apertures: Iterable[Opening | float] | None = None,
        width: float | None = None,
        **fields: Any,
    ) -> None:
        set_ = object.__setattr__
        unknown = set(fields) - set(_PROTOCOL_FIELDS)
        if unknown:
            raise ValueError(f"unknown study field(s) {sorted(unknown)}")
        scene = as_scene(scene)
        if width is not None:
            scene = scene.replace(width=width)
        protocol = as_protocol(protocol)
        if fields:
            protocol = protocol.replace(**fields)
        set_(self, "model", as_model(model))
        set_(self, "scene", scene.closed())
        if protocol.n < 1:
            # A study discharges its packings and reports on them: with no disks every unit
            # would run and the report would fail at the end (issue 30).
            raise ValueError(f"a study needs disks: n must be >= 1, got {protocol.n}")
        set_(self, "protocol", protocol)
        if isinstance(gammas, (str, bytes)) or not isinstance(gammas, Iterable):
            raise TypeError(f"gammas must be an iterable of numbers, got {type(gammas).__name__}")
        gammas = tuple(as_real(g, "gamma") for g in gammas)
        if not gammas or min(gammas) <= 0 or len(set(gammas)) != len(gammas):
            raise ValueError(f"gammas must be distinct numbers > 0, got {gammas}")
        set_(self, "gammas", gammas)
        if openings is not None and apertures is not None:
            raise ValueError("give openings= or apertures=, not both")
        if openings is None and apertures is None:
            # A scene's openings are part of it (a hopper's is the gap between its walls'
            # feet): the paper's widths would pass under its walls, which the core refuses.
            chosen = scene.openings or APERTURES
        else:
            chosen = openings if openings is not None else apertures
        if isinstance(chosen, (str, bytes)) or not isinstance(chosen, Iterable):
            raise TypeError(f"openings must be an iterable of openings or widths, got {type(chosen).__name__}")
        placed = tuple(_as_item(o, scene) for o in chosen)
        if not placed:
            raise ValueError("a study needs at least one opening")
        if len(set(placed)) != len(placed):
            raise ValueError(f"the study's openings must be distinct, got {placed}")
        set_(self, "openings", placed)
        set_(self, "segment_taps", as_count(segment_taps, "segment_taps", minimum=1))
        set_(self, "discharge_batch", as_count(discharge_batch, "discharge_batch", minimum=1))
        set_(self, "scale", check_label(scale, "scale"))
        set_(self, "discharge_streams", as_streams(discharge_streams))
        set_(self, "flows", as_flows(flows))

    @classmethod
    def at_scale(cls, scale: str, **overrides: Any) -> StudySpec:
        """The named protocol ``scale`` (:data:`SCALES`) with ``overrides`` on top (``None``
        values are ignored); the scale's model changes apply unless the model sets them."""
        if scale not in SCALES:
            raise ValueError(f"scale must be one of {tuple(SCALES)}, got {scale!r}")
        options = {k: v for k, v in overrides.items() if v is not None}
        model = as_model(options.pop("model", None))
        for name, value in SCALE_MODELS[scale].items():
            if getattr(model, name) is None:
                model = model.replace(**{name: value})
        protocol = options.pop("protocol", None) or PROTOCOL_SCALES[scale]
        # An override of the scale's taps, saves or replicas makes a study of other values:
        # labelled "custom", not by the scale it started from.
        return cls(model=model, protocol=protocol, scale=scale, **options).relabelled()

    @property
    def described_scale(self) -> str:
        """The label as it describes the study's values: :attr:`scale`, or ``"custom"``
        when :attr:`scale` names a scale (:data:`SCALES`: ``"paper"``, ``"quick"``) whose
        taps, saves and replicas the protocol does not have. A label that names no scale
        is the user's and is kept. A study recorded with such a label keeps it (it is part
        of its key); the plan and the report show this one."""
        named = PROTOCOL_SCALES.get(self.scale)
        if named is not None and any(getattr(self.protocol, f) != getattr(named, f) for f in _SCALE_FIELDS):
            return "custom"
        return self.scale

    def relabelled(self) -> StudySpec:
        """This spec with :attr:`described_scale` as its label: what a new study is given
        (:meth:`at_scale`, :meth:`from_toml`, ``granjam reproduce --config``), so that a
        ``scale = "quick"`` file whose taps were edited runs as ``"custom"``."""
        label = self.described_scale
        return self if label == self.scale else self.replace(scale=label)

    def with_recorded_label(self, recorded: StudySpec) -> StudySpec:
        """This spec with ``recorded``'s label when the two differ in the label only: a
        study recorded before labels described their values (its ``"quick"`` may have
        other taps) continues under its own label, and key, when the same command is run
        again, rather than being refused. Otherwise this spec, unchanged."""
        if recorded.scale == self.scale or recorded.described_scale != self.described_scale:
            return self
        adopted = self.replace(scale=recorded.scale)
        # The stream scheme may differ too (a study of before December 2026): adopted
        # separately, by the caller (granjam reproduce), so it is left out of the test.
        same = adopted.replace(discharge_streams=recorded.discharge_streams).key == recorded.key
        return adopted if same else self

    def replace(self, **changes: Any) -> StudySpec:
        """A copy with ``changes`` (fields, or protocol-field and ``width`` shorthands)."""
        current = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        return StudySpec(**{**current, **changes})

    # -- shorthands ----------------------------------------------------------------

    @property
    def apertures(self) -> tuple[float, ...]:
        """The openings' widths (of a group: its openings' common width, NaN when they
        differ)."""
        return tuple(_item_width(o) for o in self.openings)

    @property
    def has_groups(self) -> bool:
        """Whether some item opens several openings at once (the discharges table then has
        the ``openings``, ``s_by_opening`` and ``blocked_by_opening`` columns)."""
        return any(isinstance(o, tuple) for o in self.openings)

    def __getattr__(self, name: str) -> Any:
        # spec.n, spec.seed, ... read the protocol; spec.width the scene.
        if name in _PROTOCOL_FIELDS:
            return getattr(self.protocol, name)
        if name == "width":
            return self.scene.width
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")

    # -- the work ----------------------------------------------------------------

    @property
    def total_taps(self) -> int:
        return self.protocol.total_taps

    @property
    def saves_per_replica(self) -> int:
        return self.protocol.saves_per_replica

    @property
    def packings_per_gamma(self) -> int:
        return self.protocol.packings

    def segments(self) -> list[tuple[int, int]]:
        """The chain segments as ``(first tap, last tap)``: tap 0 (the initial deposit)
        belongs to the first."""
        bounds = list(range(0, self.total_taps, self.segment_taps)) + [self.total_taps]
        return [(a if a == 0 else a + 1, b) for a, b in zip(bounds, bounds[1:])]

    def batches(self) -> list[tuple[int, int]]:
        """The discharge batches as ``[first packing, last packing + 1)`` of a Γ."""
        p = self.packings_per_gamma
        return [(a, min(a + self.discharge_batch, p)) for a in range(0, p, self.discharge_batch)]

    def sequences(self) -> list[tuple[int, int]]:
        """The flow sequences of each Γ as ``(item, packing)``: the index of the opening
        (item) in :attr:`openings` and of the packing that starts it (none without
        :attr:`flows`)."""
        if self.flows is None:
            return []
        starts = self.flows.starts(self.packings_per_gamma)
        return [(j, i) for j in range(len(self.openings)) for i in starts]

    def units(self) -> int:
        """Units of work: every segment of every chain, every discharge batch, and every
        segment of every flow sequence."""
        flows = len(self.sequences()) * len(self.flows.segments()) if self.flows is not None else 0
        return len(self.gammas) * (self.protocol.replicas * len(self.segments()) + len(self.batches()) + flows)

    # -- identity ----------------------------------------------------------------

    def _flat(self) -> dict[str, Any] | None:
        """The spec in the flat form studies were recorded in before the scene and the
        protocol became values (December 2026), or None when it needs more (openings off
        the middle, or a scene with obstacles, walls or polygons, which the flat form has no field for): the
        form its key is computed from, so that recorded studies keep their keys."""
        middle = self.scene.width / 2
        if self.has_groups or self.scene.obstacles or self.scene.walls or self.scene.polygons:
            return None
        if any(o.center != middle for o in self.openings):  # type: ignore[union-attr]
            return None
        if self.protocol.sizes is not None:
            return None  # disks of several sizes: the flat form has no field for them
        out: dict[str, Any] = {"model": self.model.to_dict(), "gammas": list(self.gammas)}
        out["apertures"] = list(self.apertures)
        p = self.protocol
        out.update(n=p.n, width=self.scene.width, equilibration_taps=p.equilibration_taps)
        out.update(production_taps=p.production_taps, save_every=p.save_every, replicas=p.replicas, seed=p.seed)
        out.update(initial_packing=p.initial_packing, margin=p.margin, segment_taps=self.segment_taps)
        out.update(discharge_batch=self.discharge_batch, scale=self.scale)
        out.update(self._streams_field())
        out.update(self._flows_field())
        return out

    def _flows_field(self) -> dict[str, Any]:
        """The flows as recorded: absent without them, so that every spec of before flows
        keeps its dict and key."""
        return {} if self.flows is None else {"flows": self.flows.to_dict()}

    def _streams_field(self) -> dict[str, str]:
        """The discharge-stream scheme as recorded: absent for ``"by_index"``, the scheme
        of every study recorded before the field existed (so their keys hold); present
        otherwise (so a study of another scheme has another key)."""
        return {} if self.discharge_streams == "by_index" else {"discharge_streams": self.discharge_streams}

    def to_dict(self) -> dict[str, Any]:
        """The spec as plain values: the flat form when it suffices (what every study so far
        recorded; never for a scene with obstacles, walls or polygons, or disks of several sizes), else ``model``, ``scene``, ``protocol``, ``gammas``, ``openings``,
        ``segment_taps``, ``discharge_batch``, ``scale``."""
        flat = self._flat()
        if flat is not None:
            return flat
        return {
            "model": self.model.to_dict(), "scene": self.scene.to_dict(), "protocol": self.protocol.to_dict(),
            "gammas": list(self.gammas), "openings": [_item_dict(o) for o in self.openings],
            "segment_taps": self.segment_taps, "discharge_batch": self.discharge_batch, "scale": self.scale,
            **self._streams_field(), **self._flows_field(),
        }  # fmt: skip

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> StudySpec:
        """A spec from :meth:`to_dict`'s mapping (either form)."""
        if not isinstance(data, Mapping):
            raise TypeError(f"a study spec is read from a mapping, got {type(data).__name__}")
        data = dict(data)
        # Recorded before the field existed: the discharges drew their streams by index.
        data.setdefault("discharge_streams", "by_index")
        data["model"] = Model.from_dict(data.get("model", {}))
        if "scene" in data:
            data["scene"] = Scene.from_dict(data["scene"])
        if "protocol" in data:
            data["protocol"] = Protocol.from_dict(data["protocol"])
        if "openings" in data:
            data["openings"] = tuple(_item_from(o) for o in data["openings"])
        return cls(**data)

    def to_toml(self, header: Iterable[str] = ()) -> str:
        """The spec as a commented TOML document (``granjam config``; a study folder's
        ``study.toml``): each field with its meaning, unit and choices (from the
        docstrings and the core), ``header`` lines first. :meth:`from_toml` reads it back
        as an equal spec, with the same :attr:`key`."""
        from .._config import study_toml

        return study_toml(self, header)

    @classmethod
    def from_toml(cls, text: str) -> StudySpec:
        """A spec from a TOML document of :meth:`to_dict`'s fields (:meth:`to_toml`);
        a missing field takes its default (``discharge_streams`` too: a study file is
        written by a user, not recorded by an earlier granjam, so :meth:`from_dict`'s
        reading of a missing scheme as the old one does not apply). A document that
        sets no field is refused: it would be the paper's whole study, unsaid. A
        ``scale`` naming a scale whose taps the document changed reads as ``"custom"``
        (:meth:`relabelled`)."""
        from .._config import read_toml, refuse_empty_study

        data = read_toml(text, "study")
        refuse_empty_study(data, "the study file")
        data.setdefault("discharge_streams", "by_identity")
        return cls.from_dict(data).relabelled()

    @property
    def key(self) -> str:
        """A stable hash of the spec (canonical JSON of :meth:`to_dict`, the model in its
        canonical form)."""
        data = self.to_dict()
        data["model"] = self.model.canonical()
        text = json.dumps(data, sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def differences(self, other: StudySpec) -> list[str]:
        """``field: this != other`` for every field that differs (the model and the flows
        field by field)."""
        a, b = self.to_dict(), other.to_dict()
        a["discharge_streams"], b["discharge_streams"] = self.discharge_streams, other.discharge_streams
        out = []
        for name in sorted(set(a) | set(b)):
            if name in ("model", "flows") and name in a and name in b:
                # Either side's fields: a field recorded only when set (flows.disks) may be on one side alone.
                keys = [*a[name], *(k for k in b[name] if k not in a[name])]
                out += [
                    f"{name}.{k}: {a[name].get(k)!r} != {b[name].get(k)!r}"
                    for k in keys
                    if a[name].get(k) != b[name].get(k)
                ]
            elif a.get(name) != b.get(name):
                out.append(f"{name}: {a.get(name)!r} != {b.get(name)!r}")
                if name == "discharge_streams":
                    out[-1] += (
                        " (the study recorded its discharges with the other stream scheme; "
                        "to continue it, pass discharge_streams=" + repr(b[name]) + " to StudySpec)"
                    )
        return out

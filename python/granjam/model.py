"""The model: every rule and numerical choice of the dynamics, as one frozen value.

A :class:`Model` is what a call needs besides its scene (disks, box, opening) and its
protocol (taps, saves, discharges). It is validated once, when it is made; it can be
compared, hashed (:attr:`Model.key`), saved and read back (dict, TOML, JSON), and it
crosses into the Rust core as one value. The defaults, the names every rule accepts
and the checks of every value come from the core (``rust/model.rs``,
``rust/rules.rs``), so there is one source of each.
``docs/reference/model.md`` states every rule, its alternatives and the measurement behind the
default.
"""

from __future__ import annotations

import dataclasses
import numbers
import operator
from dataclasses import dataclass
from typing import Any

from . import _core
from ._value import FrozenValue
from .accuracy import ACCURACY_LEVELS

__all__ = ["Model", "PRESETS"]

_DEFAULTS: dict[str, Any] = _core.default_model()
CHOICES: dict[str, tuple[str, ...]] = dict(_core.MODEL_CHOICES)
"""For each rule field, the names it accepts (from the core)."""

MAX_MC_LOOPS: int = _core.MAX_MC_LOOPS

_STEP_FIELDS = ("delta", "discharge_delta")


def _step(value: object, name: str) -> float:
    """A step length as a float: a number, or an accuracy level name resolved to its δ.
    The range (finite, at least ``ZERO_MOVE``) is the core's check (``rust/rules.rs``)."""
    if isinstance(value, str):
        if value not in ACCURACY_LEVELS:
            raise ValueError(f"{name} must be a number > 0 or one of {tuple(ACCURACY_LEVELS)}, got {value!r}")
        return ACCURACY_LEVELS[value]
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a number or an accuracy level name, got {type(value).__name__}")
    try:
        return float(value)
    except OverflowError:  # the core checks the range; an int beyond float64 never reaches it
        raise ValueError(f"{name} must be a finite number, got an integer beyond float64") from None


@dataclass(frozen=True)
class Model(FrozenValue):
    """Every rule and numerical choice of the dynamics (``docs/reference/model.md``).

    ``Model()`` is granjam's natural reading of the paper (the ``"natural"`` preset);
    ``m.replace(delta="draft")`` is a changed copy. An unknown field or a bad value
    raises ValueError (TypeError for a wrong type) naming the field and what it accepts.

    Parameters
    ----------
    delta : float or str
        Length of a fall step and arc length of a roll step, in diameters (the paper:
        0.0062), or an accuracy level name (``"draft"``, ``"standard"``, ``"paper"``,
        ``"fine"``; :func:`granjam.delta_for`), stored as its δ.
    discharge_delta : float or str, optional
        The step of discharges (``None``: ``delta``). A discharge costs about 1/δ, so
        a coarser one makes a study much cheaper (``docs/notebook/performance.md``).
    kernel : {"fast", "plain"}
        ``"fast"`` advances disks in free fall far from everything to where they may
        next meet something in one step; ``"plain"`` moves every unstable disk δ per
        sweep and is bit-identical to :mod:`granjam.reference`. Same statistics. There is
        no δ → 0 (event-driven) kernel: no event rule measured gives these statistics,
        and 55–60 % of a discharge's moves are coupled to moving contacts, which caps any
        event kernel at 1.4–2.9× the fast one at the same δ
        (``docs/notebook/delta-limit.md``); for speed, take a coarser ``discharge_delta``
        where :func:`granjam.delta_for` says its bias is affordable.
    move_order : {"sweeps", "random"}
        Every unstable disk moves once per sweep in shuffled order, or one random
        unstable disk at a time (plain kernel only).
    support_loss : {"keep", "fall"}
        A disk that loses one of two supports keeps the other and rolls on it, or falls.
    roll_arc : {"centre", "contact"}
        A roll's arc δ is measured on the centre's path (the centre turns by δ) or on
        the support's surface (it turns by 2δ).
    exit_rule : {"at_base", "fall_through"}
        When a disk falling through a discharge's opening leaves the box: as its
        centre reaches the base level (taken out at once), or after falling on
        vertically through the opening, an obstacle but a support to none, until it
        is wholly below the base.
    scale_from : float
        Height the tap's expansion is measured from, in [0, 0.5]: 0 multiplies ``y``
        by ``A`` (the paper's words); 0.5 keeps the bottom layer on the base.
    mc_loops : int
        Monte Carlo loops of a tap (the paper: "about 20"), in [0, ``MAX_MC_LOOPS``].
    mc_order : {"index", "shuffled"}
        Disks visited in increasing index in every loop, or in a fresh random order.
    mc_step : {"length", "area", "axes"}
        A displacement of length uniform in (0, A−1) in a uniform direction (the
        paper's words), uniform in the disk of radius A−1, or Δx and Δy each uniform
        in (−(A−1), A−1).
    """

    delta: float = _DEFAULTS["delta"]
    discharge_delta: float | None = _DEFAULTS["discharge_delta"]
    kernel: str = _DEFAULTS["kernel"]
    move_order: str = _DEFAULTS["move_order"]
    support_loss: str = _DEFAULTS["support_loss"]
    roll_arc: str = _DEFAULTS["roll_arc"]
    exit_rule: str = _DEFAULTS["exit_rule"]
    scale_from: float = _DEFAULTS["scale_from"]
    mc_loops: int = _DEFAULTS["mc_loops"]
    mc_order: str = _DEFAULTS["mc_order"]
    mc_step: str = _DEFAULTS["mc_step"]

    WHAT = "model"

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "delta", _step(self.delta, "delta"))
        if self.discharge_delta is not None:
            set_(self, "discharge_delta", _step(self.discharge_delta, "discharge_delta"))
        for name, allowed in CHOICES.items():
            value = getattr(self, name)
            if not isinstance(value, str):
                raise TypeError(f"{name} must be a string, one of {allowed}, got {type(value).__name__}")
            if value not in allowed:
                raise ValueError(f"{name} must be one of {allowed}, got {value!r}")
        if isinstance(self.scale_from, bool) or not isinstance(self.scale_from, numbers.Real):
            raise TypeError(f"scale_from must be a real number, got {type(self.scale_from).__name__}")
        set_(self, "scale_from", float(self.scale_from))
        if isinstance(self.mc_loops, bool):
            raise TypeError("mc_loops must be an integer, got bool")
        try:
            set_(self, "mc_loops", operator.index(self.mc_loops))
        except TypeError:
            raise TypeError(f"mc_loops must be an integer, got {type(self.mc_loops).__name__}") from None
        # Above, only the types; the core checks every value and their combinations
        # (the steps' and scale_from's ranges, mc_loops in [0, MAX_MC_LOOPS], the fast
        # kernel with the random move order: ``rust/rules.rs``), with messages that
        # name the field.
        _core.check_model(self.to_dict())

    # -- copies and presets -------------------------------------------------------

    @classmethod
    def preset(cls, name: str) -> Model:
        """A named rule set (:data:`PRESETS` lists them; ``docs/reference/model.md`` says why each)."""
        return cls.named(PRESETS, name, "preset")

    @property
    def presets(self) -> tuple[str, ...]:
        """The names of the presets equal to this model (empty if none)."""
        return tuple(name for name, m in PRESETS.items() if m == self)

    # -- the step of each part ----------------------------------------------------

    @property
    def discharge_step(self) -> float:
        """The step discharges use: ``discharge_delta``, or ``delta``."""
        return self.delta if self.discharge_delta is None else self.discharge_delta

    # -- serialisation (the rest: granjam._value.FrozenValue) -----------------------

    def canonical(self) -> dict[str, Any]:
        """The fields that identify the model: :meth:`to_dict` less the fields added
        after the key scheme was fixed (:data:`LATER_FIELDS`) while they hold their
        defaults, so that a model, and a study recorded with it, keeps its key."""
        out = self.to_dict()
        for name in LATER_FIELDS:
            if out[name] == _DEFAULT_VALUES[name]:
                del out[name]
        return out

    def __repr__(self) -> str:
        changed = [f"{n}={getattr(self, n)!r}" for n in _field_names() if getattr(self, n) != _DEFAULT_VALUES[n]]
        return f"Model({', '.join(changed)})"


def _field_names() -> tuple[str, ...]:
    return tuple(f.name for f in dataclasses.fields(Model))


_DEFAULT_VALUES = {f.name: f.default for f in dataclasses.fields(Model)}

LATER_FIELDS: tuple[str, ...] = ("exit_rule",)
"""Fields added after the model's key scheme was fixed (December 2026): left out of
:meth:`Model.canonical` at their defaults, so keys recorded before they existed hold."""

UNAC2012 = dict(
    # "a free fall of length δ ... or a roll of arc-length δ", δ = 0.0062 throughout.
    delta=0.0062,
    discharge_delta=None,
    # "choosing a disk ... allowing a free fall ... or a roll": every unstable disk
    # moves once per sweep (the fast kernel runs the same moves).
    kernel="fast",
    move_order="sweeps",
    # "this information is updated after each move": the other support is kept.
    support_loss="keep",
    # "a roll of arc-length δ over its supporting disk": the disk's own path.
    roll_arc="centre",
    # "disks that reach the bottom [over the opening] will fall vertically": they
    # leave there.
    exit_rule="at_base",
    # "multiplying the vertical coordinate of each particle by a factor A".
    scale_from=0.0,
    # "several (about 20) Monte Carlo loops".
    mc_loops=20,
    mc_order="index",
    # "a random length Δr uniformly distributed in the range 0 < Δr < A − 1".
    mc_step="length",
)
"""The rules of the ``"unac2012"`` preset, each with the words of the paper it reads
(``docs/reference/model.md``, "Presets"; the choice among the readings: ``docs/notebook/rules-study.md``)."""

PRESETS: dict[str, Model] = {
    "natural": Model(),
    "unac2012": Model(**UNAC2012),
}
"""The named rule sets: ``"natural"`` is granjam's natural reading of the paper (the
defaults); ``"unac2012"`` is the rule set, among the readings the paper's text allows,
that the rule study (issue 10) found closest to the paper's Table 1. Today the two are
equal: no reading screened moved the results materially towards the table."""


def as_model(model: object) -> Model:
    """``model``, or the default :class:`Model` for ``None``; anything else is a TypeError."""
    if model is None:
        return PRESETS["natural"]
    if not isinstance(model, Model):
        raise TypeError(f"model must be a granjam.Model, got {type(model).__name__}")
    return model

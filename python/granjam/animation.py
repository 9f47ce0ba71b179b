"""Seeing a discharge: snapshots of the flow and a GIF or MP4 of it (matplotlib.animation),
the replay of a discharge a study recorded (:func:`replay`), and of one avalanche of a
flow sequence, a :class:`granjam.Flow`'s or a study's (:func:`replay_avalanche`)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from . import _core
from ._checks import as_count
from .discharging import discharge_record, discharge_stream, stream_of
from .model import Model, as_model
from .packing import Packing
from .records import Discharge, checked_discharge_args
from .scene import Opening

__all__ = [
    "AvalancheReplay",
    "DischargeFrames",
    "Replay",
    "animate_discharge",
    "discharge_frames",
    "replay",
    "replay_avalanche",
]


@dataclass(eq=False)
class DischargeFrames:
    """Snapshots of one discharge (:func:`discharge_frames`).

    Attributes
    ----------
    positions : numpy.ndarray
        (F, N, 2) centres of every disk of the input packing at each snapshot; a disk
        that has left stays where it left (but for ``recirculating``).
    exited_count : numpy.ndarray
        (F,) how many disks had left at each snapshot: the first ``exited_count[f]`` of
        ``exited`` are gone in frame ``f`` (but for ``recirculating``).
    exited : numpy.ndarray
        Input indices of the disks that left, in order (under ``recirculating``, a disk
        as often as it left).
    kept, blocking_arch : numpy.ndarray
        Input indices of the disks left, and the blocking arch as indices into ``kept``
        (empty if the flow did not jam).
    packing : Packing
        The input packing.
    aperture, center : float
        The opening.
    every : int
        Sweeps between snapshots.
    discharge : Discharge
        The discharge recorded: the same, bit for bit, as :func:`granjam.discharge`
        with the same arguments.
    openings : tuple of Opening
        Every opening open at once (``aperture`` and ``center`` are the first's): one,
        but for an avalanche of a flow through several (:func:`replay_avalanche`).
    recirculating : bool
        Every disk out was put back above the free surface at once (an avalanche of a
        flow under ``refill="continuous"``, :func:`replay_avalanche`): no disk is ever
        gone, each is shown where it is.
    """

    positions: np.ndarray
    exited_count: np.ndarray
    exited: np.ndarray
    kept: np.ndarray
    blocking_arch: np.ndarray
    packing: Packing
    aperture: float
    center: float
    every: int
    discharge: Discharge
    openings: tuple[Opening, ...] = ()
    recirculating: bool = False

    def __len__(self) -> int:
        return len(self.positions)

    def present(self, frame: int) -> np.ndarray:
        """A boolean mask of the disks still in the box at ``frame``."""
        mask = np.ones(len(self.packing), dtype=bool)
        if not self.recirculating:
            mask[self.exited[: self.exited_count[frame]]] = False
        return mask


def discharge_frames(
    packing: Packing,
    aperture: float | None = None,
    center: float | None = None,
    model: Model | None = None,
    seed: int = 0,
    *,
    every: int = 20,
    opening: Opening | None = None,
    packing_index: int = 0,
    stream: int | None = None,
) -> DischargeFrames:
    """Discharge ``packing`` as :func:`granjam.discharge` does, with the same arguments
    and so the same random stream, and keep a snapshot of the positions every ``every``
    sweeps.

    The snapshots are recorded by the model's own kernel (the fast kernel's lazy disks
    are shown where their falls have brought them), with the sweeps move order (a model
    with ``move_order="random"`` has no sweeps and is refused). Recording changes
    nothing: :attr:`DischargeFrames.discharge` is ``granjam.discharge(packing, ...)``
    bit for bit.
    """
    group, _ = checked_discharge_args(packing, aperture, center, (), opening)
    if len(group) != 1:
        raise ValueError(f"discharge_frames records a discharge through one opening; the scene has {len(group)}")
    placed = group[0]
    every = as_count(every, "every", minimum=1)
    pos, counts, arrays = _core.discharge_frames(
        packing.positions,
        packing.supports,
        packing.scene.with_opening(placed).to_dict(),
        as_model(model).to_dict(),
        stream_of(seed, packing_index, placed, stream),
        every,
        packing._core_radii,
    )
    d = discharge_record(packing, group, arrays)
    return DischargeFrames(
        pos, counts, d.exited, d.kept, d.blocking_arch, packing, placed.width, placed.center, every, d, tuple(group)
    )


def _group_frames(
    packing: Packing,
    placed: tuple[Opening, ...],
    model: Model,
    stream: int,
    every: int,
    remove: object = (),
    recirculation: tuple[int | None, int | None] = (None, None),
):
    """:func:`discharge_frames` through the openings ``placed`` open at once, from the
    stream state ``stream``, the disks ``remove`` (indices, in the order the discharge
    takes them out) taken out first (the core records them as it discharges); with
    ``recirculation`` (the ``recirculate`` stream state and ``stop_after`` of an
    avalanche under ``refill="continuous"``), each disk out put back at once, as the
    flow's discharge puts it."""
    pos, counts, arrays = _core.discharge_frames(
        packing.positions,
        packing.supports,
        packing.scene.with_openings(placed).to_dict(),
        model.to_dict(),
        stream,
        every,
        packing._core_radii,
        [int(i) for i in np.asarray(remove, dtype=np.int64)],
        *recirculation,
    )
    d = discharge_record(packing, placed, arrays)
    # The blocking arch drawn is every opening's, as indices into kept.
    arch = np.unique(np.concatenate([np.asarray(a, dtype=np.int64) for a in d.blocking_arches]))
    return DischargeFrames(
        pos, counts, d.exited, d.kept, arch, packing, placed[0].width, placed[0].center, every, d, placed,
        recirculating=recirculation[0] is not None,
    )  # fmt: skip


@dataclass(eq=False)
class Replay:
    """A discharge a study recorded, run again (:func:`replay`).

    Attributes
    ----------
    row : int
        Its row in the study's discharges table (``granjam.load(folder).discharges``).
    recorded : pandas.Series
        That row.
    opening : Opening
        The opening of the row.
    streams : str
        The study's discharge-stream scheme (:data:`granjam.DISCHARGE_STREAMS`).
    stream : int
        The state the discharge's stream starts from (:func:`granjam.discharge_stream`).
    frames : DischargeFrames
        The replayed discharge and its snapshots.
    differences : list of str
        ``column: replayed != recorded`` for every column of the row the replay does not
        reproduce (``s``, ``jammed``, ``k``, ``span``, ``moves``): empty when it is the
        recorded discharge.
    """

    row: int
    recorded: pd.Series
    opening: Opening
    streams: str
    stream: int
    frames: DischargeFrames
    differences: list[str]

    def describe(self) -> str:
        """One line: which discharge this is and what it gave."""
        r = self.recorded
        return (
            f"row {self.row}: Γ = {r['gamma']:g}, packing {int(r['packing'])}, D = {r['D']:g}, "
            f"s = {self.frames.discharge.avalanche_size}"
            + (" as recorded" if not self.differences else f" (the table says {int(r['s'])})")
            + f" (seed {int(r['seed'])}, streams {self.streams})"
        )


def _find_row(study, row, gamma, index, aperture) -> int:
    """The row of ``study.discharges`` a replay names: ``row``, or that of packing
    ``index`` (default 0) at ``gamma`` through the opening of width ``aperture`` (each
    optional where the study has only one)."""
    table = study.discharges
    if row is not None:
        if gamma is not None or index is not None or aperture is not None:
            raise ValueError("name the discharge by its row, or by gamma, index and aperture, not both")
        row = as_count(row, "row")
        if row >= len(table):
            raise ValueError(f"row {row}: the study's discharges table has {len(table)} rows")
        return row

    def one(column: str, value, name: str):
        values = sorted(set(table[column]))
        if value is None:
            if len(values) != 1:
                raise ValueError(
                    f"the study has several {name} values ({', '.join(f'{v:g}' for v in values)}): give one"
                )
            return values[0]
        match = [v for v in values if np.isclose(v, value, rtol=1e-9, atol=0.0)]
        if not match:
            raise ValueError(f"{name} {value:g} is not in the study (it has {', '.join(f'{v:g}' for v in values)})")
        return match[0]

    if not len(table):
        raise ValueError("the study has no discharges yet")
    g, d = one("gamma", gamma, "gamma"), one("D", aperture, "aperture")
    index = 0 if index is None else as_count(index, "index")
    hits = np.flatnonzero((table["gamma"] == g) & (table["D"] == d) & (table["packing"] == index))
    if len(hits) != 1:
        at = table[table["gamma"] == g]["packing"]
        have = f"packings {at.min()}..{at.max()}" if len(at) else "none"
        raise ValueError(
            f"the study has {len(hits)} discharges of packing {index} at gamma {g:g} through D = {d:g} ({have} recorded)"
        )
    return int(hits[0])


def replay(
    study,
    row: int | None = None,
    *,
    gamma: float | None = None,
    index: int | None = None,
    aperture: float | None = None,
    every: int = 20,
) -> Replay:
    """Run again, with its snapshots, the discharge of row ``row`` of a study's
    discharges table (``granjam.load(folder).discharges``), or that of packing ``index``
    at ``gamma`` through the opening of width ``aperture``.

    The replay is the study's discharge: the same packing, the study's model (its
    discharge step and kernel), scene, seed and stream (of the study's scheme,
    :func:`granjam.discharge_stream`). :attr:`Replay.differences` lists what it does not
    reproduce of the row (nothing, unless the study was made by other code).

    Parameters
    ----------
    study : granjam.study.Study
        A study read back (:func:`granjam.load`).
    row : int, optional
        The row (its position in ``study.discharges``, sorted by Γ, packing and D).
    gamma, index, aperture : optional
        Instead of ``row``: the Γ, the packing's index at that Γ (default 0) and the
        opening's width D; Γ and D may be left out where the study has only one.
    every : int
        Sweeps between snapshots.

    Returns
    -------
    Replay

    Raises
    ------
    ValueError
        For a row, Γ, packing or D the study does not have (the message lists what it
        has), or a width two of its openings share (its table records D only).
    """
    from .study import Study

    if not isinstance(study, Study):
        raise TypeError(f"study must be a granjam Study (granjam.load), got {type(study).__name__}")
    spec = study.spec
    row = _find_row(study, row, gamma, index, aperture)
    recorded = study.discharges.iloc[row]
    label = recorded.get("openings")
    if isinstance(label, str) and "+" in label:
        raise ValueError(
            f"row {row}: a discharge through the openings {label} at once; discharge_frames records "
            "discharges through one opening"
        )
    if isinstance(label, str):
        from .study.spec import item_label

        openings = [o for o in spec.openings if not isinstance(o, tuple) and item_label(o) == label]
    else:
        openings = [o for o in spec.openings if not isinstance(o, tuple) and o.width == recorded["D"]]
    if len(openings) != 1:
        raise ValueError(
            f"row {row}: the study has {len(openings)} openings of width D = {recorded['D']:g} "
            "(its table records the width only), so the row names no one opening"
        )
    at = np.flatnonzero(
        (study.packings["gamma"] == recorded["gamma"]) & (study.packings["index"] == recorded["packing"])
    )
    if len(at) != 1:
        raise ValueError(f"row {row}: packing {int(recorded['packing'])} at gamma {recorded['gamma']:g} is not saved")
    packing = study.packing(int(at[0]))
    seed, index = int(recorded["seed"]), int(recorded["packing"])
    streams = spec.discharge_streams
    stream = discharge_stream(seed, index, openings[0], openings=spec.openings, streams=streams)
    frames = discharge_frames(packing, opening=openings[0], model=spec.model, stream=stream, every=every)
    d = frames.discharge
    replayed = {"s": d.avalanche_size, "jammed": d.jammed, "k": d.blocking_k, "moves": d.moves}
    differences = [
        f"{name}: {value} != {recorded[name]}" for name, value in replayed.items() if value != recorded[name]
    ]
    span = d.blocking_span if d.jammed else np.nan
    if not (span == recorded["span"] or (np.isnan(span) and np.isnan(recorded["span"]))):
        differences.append(f"span: {span} != {recorded['span']}")
    if recorded["discharge_delta"] != spec.model.discharge_step:
        differences.append(f"discharge_delta: {spec.model.discharge_step} != {recorded['discharge_delta']}")
    return Replay(row, recorded, openings[0], streams, stream, frames, differences)


@dataclass(eq=False)
class AvalancheReplay:
    """One avalanche of a flow sequence run again with its snapshots
    (:func:`replay_avalanche`).

    Attributes
    ----------
    avalanche : int
        Its index in the sequence.
    recorded : pandas.Series
        Its row of the flow's avalanches table (:attr:`granjam.Flow.avalanches`, or the
        study's ``avalanches``).
    recorded_exits : pandas.DataFrame or None
        The flow's exits of it (:attr:`granjam.Flow.exits`); None for a study, whose
        table does not keep the disks out.
    discharge : Discharge
        The avalanche as the sequence runs it (of ``start``, ``removed`` taken out first).
    start : Packing
        The silo as the avalanche started (after the unjam; with ``unjam="remove"``,
        the disks it takes out still in it).
    labels : numpy.ndarray
        The label of each disk of ``start`` (its index in the silo the sequence started
        from; :attr:`granjam.Flow.labels`).
    removed : numpy.ndarray
        The labels of the disks ``unjam="remove"`` took out as the avalanche started.
    frames : DischargeFrames or None
        The avalanche's snapshots, recorded by the core from ``start`` and the
        avalanche's stream (with ``unjam="remove"``, the disks ``removed`` taken out
        first, as the sequence takes them); its discharge is checked against
        ``discharge``. None under ``move_order="random"``, which has no sweeps to
        snapshot.
    after : Packing
        The silo the next avalanche starts from (jammed, refilled, not yet unjammed).
    after_labels : numpy.ndarray
        The labels of ``after``'s disks.
    differences : list of str
        ``what: replayed != recorded`` for everything the replay does not reproduce: the
        row's ``s``, ``ended``, ``k``, ``span``, ``members``, ``moves``, ``sweeps``,
        ``inside``, ``removed`` and ``opening``; a Flow's exits (disks, sweeps and
        positions, in order); the silo and labels after it, against a Flow's final ones
        where it is the flow's last avalanche and a study's checkpoint where it ends a
        segment; and ``frames:`` where the recorded snapshots' discharge is not the
        sequence's own. Empty when it is the flow's avalanche, exactly.
    stopped : bool
        The avalanche ended with the openings closed at the flow's ``disks`` out
        (``refill="continuous"``), neither jammed nor run out.
    """

    avalanche: int
    recorded: pd.Series
    recorded_exits: pd.DataFrame | None
    discharge: Discharge
    start: Packing
    labels: np.ndarray
    removed: np.ndarray
    frames: DischargeFrames | None
    after: Packing
    after_labels: np.ndarray
    differences: list[str]
    stopped: bool = False

    def describe(self) -> str:
        """One line: which avalanche this is and what it gave."""
        d = self.discharge
        return (
            f"avalanche {self.avalanche}: s = {d.avalanche_size}, "
            + (
                "stopped (the openings closed at the flow's disks out)"
                if self.stopped
                else "jammed"
                if d.jammed
                else "ran out"
            )
            + f", {len(self.removed)} disk(s) taken out first"
            + (" as recorded" if not self.differences else f" (the table says s = {int(self.recorded['s'])})")
        )


def _same_discharge(frames: Discharge, exact: Discharge) -> list[str]:
    """How the snapshots' discharge differs from the sequence's own."""
    out = []
    pairs = {
        "exited": (frames.exited, exact.exited),
        "kept": (frames.kept, exact.kept),
        "positions": (frames.packing.positions, exact.packing.positions),
        "supports": (frames.packing.supports, exact.packing.supports),
        "blocking_arch": (frames.blocking_arch, exact.blocking_arch),
    }
    for name, (a, b) in pairs.items():
        if not (np.shape(a) == np.shape(b) and np.array_equal(a, b)):
            out.append(f"frames: the snapshots' discharge has other {name} than the sequence's")
    if frames.moves != exact.moves:
        out.append(f"frames: moves {frames.moves} != {exact.moves}")
    return out


def _avalanche_differences(step, row: pd.Series, exits: pd.DataFrame | None, random_order: bool) -> list[str]:
    """What of avalanche ``step`` (the engine's) differs from its recorded ``row`` and
    ``exits`` (as :func:`granjam.flow` writes them)."""
    d = step.discharge
    members = step.start_labels[d.kept][d.blocking_arch]
    # Under refill="continuous" (its discharge recirculated) the disks removed are back at once.
    continuous = step.recirculation[0] is not None
    replayed = {
        "s": d.avalanche_size,
        "ended": "stopped" if step.stopped else "jammed" if d.jammed else "ran_out",
        "k": len(d.blocking_arch),
        "moves": d.moves,
        "inside": len(step.start_labels) - (0 if continuous else len(step.removed_labels)),
        "removed": len(step.removed_labels),
        "opening": int(d.exit_openings[-1]) if d.avalanche_size else -1,
    }
    if not random_order:
        replayed["sweeps"] = step.sweeps
    out = [f"{name}: {value} != {row[name]}" for name, value in replayed.items() if value != row[name]]
    span = d.blocking_span if len(d.blocking_arch) else np.nan
    if not (span == row["span"] or (np.isnan(span) and np.isnan(row["span"]))):
        out.append(f"span: {span} != {row['span']}")
    recorded_members = np.asarray(row["members"], dtype=np.int64)
    if not np.array_equal(members, recorded_members):
        out.append(f"members: {members.tolist()} != {recorded_members.tolist()}")
    if exits is not None:
        disks = step.start_labels[d.exited]
        if not np.array_equal(disks, exits["disk"].to_numpy()):
            out.append(f"exits: disks {disks.tolist()} != {exits['disk'].tolist()}")
        if not np.array_equal(d.exit_positions[:, 0], exits["x"].to_numpy()):
            out.append("exits: x differs")
        if not random_order and not np.array_equal(step.exit_sweeps, exits["sweep"].to_numpy()):
            out.append("exits: sweeps differ")
    return out


def _study_sequence(study, gamma, packing, item, avalanche):
    """What a replay of avalanche ``avalanche`` of a study's sequence needs: where the
    engine starts (the checkpoint of the segment before the avalanche's, or the saved
    packing), the scene, the flow's settings, the recorded row."""
    from .flowing import _settings, _Start, checked_flow_arguments
    from .study import Study, StudyFileError
    from .study.flows import sequence_seed
    from .study.spec import item_label
    from .study.storage import flow_checkpoint_path, packing_of, read_flow_checkpoint

    if not isinstance(study, Study):
        raise TypeError(f"the source must be a granjam.Flow or a Study (granjam.load), got {type(study).__name__}")
    spec = study.spec
    if spec.flows is None:
        raise ValueError(f"{study.folder}: this study has no flows")
    if gamma is None:
        if len(spec.gammas) != 1:
            raise ValueError(f"the study has several gamma values ({list(spec.gammas)}): give one")
        gamma = spec.gammas[0]
    matches = [g for g in spec.gammas if np.isclose(g, gamma, rtol=1e-9, atol=0.0)]
    if not matches:
        raise ValueError(f"gamma must be one of the study's {list(spec.gammas)}, got {gamma!r}")
    gamma = matches[0]
    packing = 0 if packing is None else as_count(packing, "packing")
    item = 0 if item is None else as_count(item, "item")
    if (item, packing) not in spec.sequences():
        raise ValueError(
            f"no flow sequence from packing {packing} through item {item}: the study starts one from packings "
            f"{spec.flows.starts(spec.packings_per_gamma)} through items 0..{len(spec.openings) - 1}"
        )
    if avalanche >= spec.flows.avalanches:
        raise ValueError(f"avalanche {avalanche}: the study's sequences have {spec.flows.avalanches} avalanches")
    opening = spec.openings[item]
    table = study.avalanches
    hit = table[
        (table["gamma"] == gamma)
        & (table["item"] == item_label(opening))
        & (table["packing"] == packing)
        & (table["avalanche"] == avalanche)
    ]
    if len(hit) != 1:
        raise ValueError(
            f"avalanche {avalanche} of the sequence from packing {packing} of gamma {gamma:g} through item {item} is "
            "not in the study's avalanches table (the study is incomplete, or its silo ran out before)"
        )
    seed = sequence_seed(spec.protocol.seed, gamma, packing, opening)
    group = list(opening) if isinstance(opening, tuple) else opening
    checked = checked_flow_arguments(
        spec.scene, group, avalanches=spec.flows.avalanches, model=spec.model, seed=seed,
        **spec.flows.flow_arguments(),
    )  # fmt: skip
    n = spec.protocol.n
    settings = _settings(checked, n)
    scene = spec.scene.with_openings(checked["openings"])
    a = next(a for a, b in spec.flows.segments() if a <= avalanche < b)
    before = next((s for s in spec.flows.segments() if s[1] == a), None)
    path = None if before is None else flow_checkpoint_path(study.folder, gamma, item, packing, *before)
    if path is not None and path.exists():
        # The segment's own start, as the study ran it (bit for bit the same as from
        # the packing: the segments change nothing in the avalanches).
        state = read_flow_checkpoint(path, spec.key)
        if state["avalanche"] != a:
            raise StudyFileError(f"{path}: at avalanche {state['avalanche']}, expected {a}")
        silo = packing_of(state, spec.scene)
        radius_of = np.full(n, np.nan)
        radius_of[state["labels"]] = silo.radii
        start = _Start(state["avalanche"], silo, state["labels"], radius_of, state["out_total"], state["jammed"])
    else:
        at = np.flatnonzero((study.packings["gamma"] == gamma) & (study.packings["index"] == packing))
        if len(at) != 1:
            raise ValueError(f"{study.folder}: packing {packing} of gamma {gamma:g} is not saved")
        start = _Start.fresh(study.packing(int(at[0])))
    b = next(b for a, b in spec.flows.segments() if a <= avalanche < b)
    after = flow_checkpoint_path(study.folder, gamma, item, packing, a, b) if avalanche == b - 1 else None
    return start, scene, spec.model, settings, hit.iloc[0], None, after


def replay_avalanche(
    source,
    avalanche: int,
    *,
    start: Packing | None = None,
    gamma: float | None = None,
    packing: int | None = None,
    item: int | None = None,
    every: int = 20,
) -> AvalancheReplay:
    """Run again, with its snapshots, avalanche ``avalanche`` of a flow sequence: of a
    :class:`granjam.Flow` (``start``: the packing it started from) or of a study's
    sequence from packing ``packing`` of ``gamma`` through opening ``item``
    (:meth:`granjam.study.Study.sequence`).

    The sequence is run again up to the avalanche by the flow's own engine (a study's
    from the checkpoint of the segment before), and the avalanche's discharge is
    recorded from the same silo and stream. :attr:`AvalancheReplay.differences` lists
    what it does not reproduce of the flow's records: its s, arch, moves and sweeps,
    the exits in order (a Flow's), the final silo (where it is the flow's last
    avalanche), and the snapshots' discharge against the sequence's.

    Parameters
    ----------
    source : Flow or granjam.study.Study
        The flow (:func:`granjam.flow`, holding its avalanches from 0) or the study
        (:func:`granjam.load`).
    avalanche : int
        The avalanche's index in the sequence (one the flow's table holds).
    start : Packing
        With a Flow: the packing it started from (a Flow does not keep it).
    gamma, packing, item : optional
        With a study: the Γ (may be left out where the study has one), the index of the
        packing that starts the sequence at that Γ (default 0) and of the opening (item)
        in the spec's openings (default 0).
    every : int
        Sweeps between snapshots.

    Returns
    -------
    AvalancheReplay

    Raises
    ------
    TypeError, ValueError
        For a bad source or argument; an avalanche the flow does not hold (named, with
        how many it holds).
    """
    from .flowing import Flow, _Start, _steps

    if isinstance(avalanche, bool) or not isinstance(avalanche, (int, np.integer)):
        raise TypeError(f"avalanche must be an int, got {type(avalanche).__name__}")
    avalanche = int(avalanche)
    if avalanche < 0:
        raise ValueError(f"avalanche must be >= 0, got {avalanche}")
    every = as_count(every, "every", minimum=1)
    if isinstance(source, Flow):
        if (gamma, packing, item) != (None, None, None):
            raise ValueError("gamma, packing and item name a study's sequence; a Flow is replayed from start=")
        if not isinstance(start, Packing):
            raise TypeError(
                f"start must be the Packing the flow started from (a Flow does not keep it), got {type(start).__name__}"
            )
        table = source.avalanches
        held = table["avalanche"].to_numpy() if len(table) else np.zeros(0, dtype=np.int64)
        if not len(held) or held[0] != 0:
            raise ValueError("the flow does not hold its avalanches from 0 (a resumed part): replay the whole flow")
        if avalanche >= len(held):
            raise ValueError(f"avalanche {avalanche}: the flow has {len(held)} avalanches (0..{len(held) - 1})")
        if len(start) != source.settings["n"]:
            raise ValueError(f"start has {len(start)} disks; the flow started from {source.settings['n']}")
        engine = _Start.fresh(start), source.scene, source.model, source.settings
        checkpoint = None
        row = table.iloc[avalanche]
        exits = source.exits[source.exits["avalanche"] == avalanche].reset_index(drop=True)
    else:
        if start is not None:
            raise ValueError("start= is the packing a Flow started from; a study's sequence starts from its own")
        *engine, row, exits, checkpoint = _study_sequence(source, gamma, packing, item, avalanche)
    begin, scene, model, settings = engine
    placed = scene.openings
    state: dict = {}
    step = None
    # The flow's own stops: under refill="continuous" its disks set when the openings close.
    for each in _steps(begin, scene, model, settings, avalanche + 1, settings["disks"], state):
        step = each  # only the last is kept: a silo per avalanche would pile up
    if step is None or step.index != avalanche:
        raise ValueError(f"avalanche {avalanche}: the sequence ended before it (its silo ran out)")
    differences = _avalanche_differences(step, row, exits, model.move_order == "random")
    frames = None
    if model.move_order != "random":
        from .discharging import discharge_stream

        stream = discharge_stream(settings["seed"], avalanche, placed[0] if len(placed) == 1 else placed)
        frames = _group_frames(step.start, placed, model, stream, every, step.removed, step.recirculation)
        differences += _same_discharge(frames.discharge, step.discharge)
    if isinstance(source, Flow) and avalanche == len(source.avalanches) - 1:
        after = state["packing"]
        if not (
            np.array_equal(after.positions, source.packing.positions)
            and np.array_equal(after.supports, source.packing.supports)
        ):
            differences.append("packing: the silo after it is not the flow's final packing")
        if not np.array_equal(state["labels"], source.labels):
            differences.append("labels: the labels after it are not the flow's")
    if checkpoint is not None and checkpoint.exists():
        from .study.storage import read_flow_checkpoint

        saved = read_flow_checkpoint(checkpoint, source.spec.key)
        if not (
            np.array_equal(state["packing"].positions, saved["positions"])
            and np.array_equal(state["packing"].supports, saved["supports"])
            and np.array_equal(state["labels"], saved["labels"])
        ):
            differences.append(f"packing: the silo after it is not the study's checkpoint {checkpoint.name}")
    return AvalancheReplay(
        avalanche, row, exits, step.discharge, step.start, step.start_labels, step.removed_labels, frames,
        state["packing"], state["labels"], differences, step.stopped,
    )  # fmt: skip


def animate_discharge(
    frames: DischargeFrames,
    path: str | Path,
    *,
    fps: int = 15,
    dpi: int = 90,
    window: float | None = 7.0,
) -> Path:
    """Write ``frames`` as a GIF (``.gif``, Pillow) or an MP4 (``.mp4``, ffmpeg).

    The opening is drawn as a gap in the base, the bulk arches of the initial packing in
    red in the first frame, disks that move in grey and disks at rest in light grey, the
    blocking arch filled in orange in the last frame, and the scene's fixed obstacles and
    polygons filled dark, its walls as thick dark lines. ``window`` is the height shown
    above the base (``None``: the whole packing).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib import animation
    from matplotlib.collections import EllipseCollection
    from matplotlib.lines import Line2D

    from .arch_analysis import arches
    from .plots import draw_obstacles, draw_polygons, draw_walls, fixed_top

    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".gif", ".mp4"):
        raise ValueError(f"the animation is written as .gif or .mp4, got {path.name!r}")
    width = frames.packing.width
    scene = frames.packing.scene
    if window is not None:
        top = window
    else:  # the whole packing, and the fixed bodies where they stand higher
        top = max(float(frames.positions[0][:, 1].max()) + 1.0, fixed_top(scene) + 0.5)
    fig, ax = plt.subplots(figsize=(6, 6 * top / width if window is None else 6 * top / min(width, 2 * top)))
    gaps = sorted((o.center - o.width / 2, o.center + o.width / 2) for o in frames.openings) or [
        (frames.center - frames.aperture / 2, frames.center + frames.aperture / 2)
    ]
    shown = sorted(frames.openings, key=lambda o: o.center)
    widths = ", ".join(f"{o.width:g}" for o in shown) if shown else f"{frames.aperture:g}"
    ends = [0.0, *(x for gap in gaps for x in gap), width]
    for lo, hi in zip(ends[::2], ends[1::2]):  # the base between the gaps
        ax.plot([lo, hi], [0, 0], "k-", lw=2)
    ax.plot([0, 0, width, width], [top, 0, 0, top], "k-", lw=1)
    ax.set_xlim(-0.5, width + 0.5)
    ax.set_ylim(-1.5, top)
    ax.set_aspect("equal")
    ax.set_xlabel("x / d")
    ax.set_ylabel("y / d")
    disks = EllipseCollection(
        np.ones(len(frames.packing)), np.ones(len(frames.packing)), np.zeros(len(frames.packing)),
        units="xy", offsets=frames.positions[0], offset_transform=ax.transData, edgecolors="0.3", linewidths=0.3,
    )  # fmt: skip
    ax.add_collection(disks)
    obstacles = draw_obstacles(ax, frames.packing.scene)
    walls = draw_walls(ax, frames.packing.scene)
    polygons = draw_polygons(ax, scene)
    arch_lines = []
    for members in arches(frames.packing)["members"]:
        xy = frames.positions[0][np.asarray(members)]
        (line,) = ax.plot(xy[:, 0], xy[:, 1], "-", color="tab:red", lw=1)
        arch_lines.append(line)
    title = ax.set_title("")
    legend = [
        Line2D([], [], color="k", lw=2, label=f"base, opening{'s' if len(shown) > 1 else ''} D = {widths}"),
        Line2D([], [], color="tab:red", lw=1, label="bulk arches (start)"),
        Line2D([], [], marker="o", ls="", color="0.55", label="moving disks"),
        Line2D([], [], marker="o", ls="", color="0.85", mec="0.3", label="disks at rest"),
        Line2D([], [], marker="o", ls="", color="tab:orange", label="blocking arch (end)"),
        *([obstacles] if obstacles is not None else []),
        *([walls] if walls is not None else []),
        *([polygons] if polygons is not None else []),
    ]
    ax.legend(handles=legend, loc="upper right", fontsize=6, framealpha=0.9)
    blocking = frames.kept[frames.blocking_arch] if len(frames.blocking_arch) else np.array([], dtype=np.int64)

    def draw(f: int):
        here = frames.present(f)
        xy = frames.positions[f]
        moved = np.zeros(len(here), dtype=bool)
        if f > 0:
            moved = np.any(xy != frames.positions[f - 1], axis=1)
        colours = np.where(moved[:, None], [[0.55, 0.55, 0.55, 1.0]], [[0.85, 0.85, 0.85, 1.0]])
        colours[~here] = [0, 0, 0, 0]
        if f == len(frames) - 1 and len(blocking):
            colours[blocking] = matplotlib.colors.to_rgba("tab:orange")
        disks.set_offsets(xy)
        disks.set_facecolors(colours)
        disks.set_edgecolors(np.where(here[:, None], [[0.3, 0.3, 0.3, 1.0]], [[0, 0, 0, 0]]))
        for line in arch_lines:
            line.set_visible(f == 0)
        gone = int(frames.exited_count[f])
        title.set_text(
            f"sweep {f * frames.every}: s = {gone} disks out"
            + ("  (jammed)" if f == len(frames) - 1 and len(blocking) else "")
        )
        return [disks, title, *arch_lines]

    fig.tight_layout()
    anim = animation.FuncAnimation(fig, draw, frames=len(frames), blit=False)
    writer = animation.PillowWriter(fps=fps) if suffix == ".gif" else animation.FFMpegWriter(fps=fps)
    tmp = path.with_name(f".{path.stem}.tmp{suffix}")
    try:
        anim.save(tmp, writer=writer, dpi=dpi)
        tmp.replace(path)
    finally:
        tmp.unlink(missing_ok=True)
        plt.close(fig)
    return path

"""The units of work of a study, each run through the library and written atomically.

A unit is a segment of one tapping chain (``segment_taps`` taps, run by
:func:`granjam.tapping.run_segments` and ending in a checkpoint of the chain's packing
and random stream) or a batch of discharges (:func:`granjam.discharges`). Every unit's
output is a file of its own, written to a temporary name and renamed, so an interrupted
run loses at most the units in flight, and running it again skips what is done and
continues each chain from its last checkpoint, bit for bit.
"""

from __future__ import annotations

import socket
import time
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from .._build import provenance
from ..discharging import discharges
from ..tapping import run_segments
from .manifest import batch_unit, check_file, read_records, record_unit, segment_unit, unit_done
from .spec import StudySpec
from .storage import (
    StudyFileError,
    avalanches_path,
    batch_path,
    checkpoint_path,
    flow_checkpoint_path,
    flow_unit,
    packing_of,
    part_path,
    read_checkpoint,
    read_flow_checkpoint,
    read_table,
    write_checkpoint,
    write_flow_checkpoint,
    write_table,
)

__all__ = ["pending", "read_recorded", "run_batch", "run_chain", "run_flow_segment", "run_segment", "run_sequence"]


def git_commit() -> str | None:
    """The commit granjam runs from: the work tree's HEAD for an editable install, else
    the commit stamped into the extension at build time (:func:`granjam._build.provenance`)."""
    return provenance()["git_commit"]


def file_meta(spec: StudySpec) -> dict[str, Any]:
    """What every Parquet file of the study carries in its metadata: the study's key and
    spec (model, protocol, seeds), and who wrote it (version, commit, host)."""
    from .. import __version__

    return {
        "study_key": spec.key, "spec": spec.to_dict(), "model": spec.model.to_dict(), "granjam_version": __version__,
        **provenance(), "host": socket.gethostname(),
    }  # fmt: skip


def as_spec(spec: StudySpec | dict) -> StudySpec:
    """A spec, or one read from its dict (what a Dask task receives)."""
    return spec if isinstance(spec, StudySpec) else StudySpec.from_dict(spec)


def read_recorded(
    folder: Path, spec: StudySpec, records: dict, table: str, gamma: float | None = None, strict: bool = True
) -> tuple[pd.DataFrame, list[str]]:
    """The rows of ``table`` in the files the manifest lists (of one Γ with ``gamma``),
    each checked against its record; and the files listed but missing. A file whose
    bytes or rows differ from its record is a :class:`StudyFileError` naming it (with
    ``strict``), else it counts as missing."""
    from .storage import SCHEMAS, gamma_name

    prefix = None if gamma is None else f"{table}/{gamma_name(gamma)}_"
    frames, missing = [], []
    for record in records.values():
        for rel, entry in sorted(record["files"].items()):
            if not rel.startswith(f"{table}/") or (prefix is not None and not rel.startswith(prefix)):
                continue
            problem = check_file(folder, rel, entry)
            if problem == "missing":
                missing.append(rel)
                continue
            if problem is not None:
                if not strict:
                    missing.append(rel)
                    continue
                raise StudyFileError(
                    f"{folder / rel}: {problem}; remove it and rerun the study's command to rebuild it"
                )
            frame = read_table(folder / rel, table, spec.key)
            if len(frame) != entry["rows"]:
                raise StudyFileError(
                    f"{folder / rel}: {len(frame)} rows, written with {entry['rows']}; remove it and rerun the "
                    "study's command to rebuild it"
                )
            frames.append(frame)
    frame = pd.concat(frames, ignore_index=True) if frames else pd.DataFrame(columns=list(SCHEMAS[table]))
    return frame, missing


def run_segment(folder: Path, spec: StudySpec, gamma: float, replicas: list[int], a: int, b: int, threads: int) -> None:
    """Taps ``a..b`` of the chains ``replicas`` of ``gamma`` (all standing at tap
    ``a - 1``, or not started for ``a = 0``), in one parallel call; writes each chain's
    series and packings parts, then its checkpoint."""
    start = time.perf_counter()
    starts = []
    for r in replicas:
        if a == 0:
            starts.append((r, None))
        else:
            path = checkpoint_path(folder, gamma, r, a - 1)
            state = read_checkpoint(path, spec.key)
            if state[0] != a - 1:
                raise StudyFileError(f"{path}: at tap {state[0]}, expected {a - 1}")
            starts.append((r, state))
    protocol = spec.protocol
    segments = run_segments(
        spec.model, spec.scene, protocol, gamma, starts, threads, progress=False, until=b, radii=protocol.radii
    )
    rows = segments.series_table(gamma, protocol)
    ids = segments.saved_ids
    meta = file_meta(spec)
    for k, r in enumerate(replicas):
        mine = rows[rows["replica"] == r]
        series_path = part_path(folder, "series", gamma, r, a, b)
        write_table(series_path, "series", mine, meta)
        saved = np.flatnonzero(ids[:, 0] == r)
        taps = ids[saved, 1]
        index = r * spec.saves_per_replica + (taps - protocol.equilibration_taps) // protocol.save_every - 1
        at = mine.set_index("tap").loc[taps]
        n = protocol.n
        packings = pd.DataFrame(
            {
                "gamma": gamma, "replica": r, "tap": taps, "index": index, "seed": protocol.seed,
                "phi": at["phi"].to_numpy(), "arches": at["arches"].to_numpy(),
                "arches_per_particle": at["arches_per_particle"].to_numpy(),
                "mean_arch_size": at["mean_arch_size"].to_numpy(),
                "positions": list(segments.saved_positions[saved].reshape(len(saved), 2 * n)),
                "supports": list(segments.saved_supports[saved].reshape(len(saved), 2 * n)),
            }
        )  # fmt: skip
        if protocol.radii is not None:
            # Every saved packing's radii (the protocol's: each tap keeps them), so that a
            # packings file is whole without its study's spec.
            packings["radii"] = [protocol.radii] * len(packings)
        packings_path = part_path(folder, "packings", gamma, r, a, b)
        write_table(packings_path, "packings", packings, meta)
        tap, positions, supports, rng_state = segments.states[k]
        state_path = checkpoint_path(folder, gamma, r, tap)
        write_checkpoint(state_path, tap, positions, supports, rng_state, spec.key)
        files = {series_path: len(mine), packings_path: len(packings), state_path: 1}
        # The chains ran side by side: each unit's time is the whole call's.
        record_unit(folder, segment_unit(gamma, r, a, b), files, spec.key, time.perf_counter() - start)


def run_chain(folder: str | Path, spec: StudySpec | dict, gamma: float, replica: int, threads: int = 1) -> int:
    """Every segment chain ``replica`` of ``gamma`` still lacks, in order (a Dask task).
    Returns the number of segments run."""
    folder, spec = Path(folder), as_spec(spec)
    records = read_records(folder, spec.key)
    count = 0
    for a, b in spec.segments():
        # In order: a segment is rebuilt from the checkpoint of the one before it.
        if not unit_done(folder, records, segment_unit(gamma, replica, a, b)):
            run_segment(folder, spec, gamma, [replica], a, b, threads)
            count += 1
    return count


def run_batch(
    folder: str | Path, spec: StudySpec | dict, gamma: float, first: int, last: int, threads: int = 1, *_after
) -> int:
    """Discharges of packings ``first..last-1`` of ``gamma`` (a Dask task; ``_after``
    are the chain tasks it waits for), with the streams of the spec's scheme
    (:attr:`StudySpec.discharge_streams`). Returns 1 if it ran, 0 if already done."""
    start = time.perf_counter()
    folder, spec = Path(folder), as_spec(spec)
    records = read_records(folder, spec.key)
    unit = batch_unit(gamma, first, last)
    if unit_done(folder, records, unit):
        return 0
    table, _ = read_recorded(folder, spec, records, "packings", gamma)
    rows = table[(table["index"] >= first) & (table["index"] < last)].sort_values("index")
    if len(rows) != last - first:
        raise StudyFileError(f"{folder}: packings {first}..{last - 1} of gamma {gamma:g} are not all saved yet")
    packings = [packing_of(row, spec.scene) for row in rows.itertuples()]
    seed = spec.protocol.seed
    # The packings' indices in the Γ's set, so that each discharge draws its stream
    # whatever the batch (and, by index, the numbering the whole set's call gives).
    out = discharges(
        packings, spec.openings, None, spec.model, seed, threads=threads, first_packing=first,
        streams=spec.discharge_streams,
    )  # fmt: skip
    out["packing"] = out["packing"] + first
    if spec.has_groups:
        out = _by_opening_lists(out)
    out = out.merge(rows[["index", "replica", "tap"]], left_on="packing", right_on="index").drop(columns="index")
    out.insert(0, "gamma", gamma)
    out["seed"] = seed
    out["discharge_delta"] = spec.model.discharge_step
    path = batch_path(folder, gamma, first, last)
    write_table(path, "discharges", out, file_meta(spec))
    record_unit(folder, unit, {path: len(out)}, spec.key, time.perf_counter() - start)
    return 1


def _by_opening_lists(out: pd.DataFrame) -> pd.DataFrame:
    """The per-opening columns of :func:`granjam.discharges` for items that open several
    openings at once (``s_0``, ``blocked_0``, ... padded with -1) as the two list columns
    of a study's discharges table, each as long as its item's openings, and the item's
    name (``openings``) kept."""
    width = len([c for c in out.columns if c.startswith("s_")])
    counts = out["openings"].str.count(r"\+").to_numpy() + 1
    s = out[[f"s_{i}" for i in range(width)]].to_numpy()
    blocked = out[[f"blocked_{i}" for i in range(width)]].to_numpy()
    out = out.drop(columns=["item", *[f"s_{i}" for i in range(width)], *[f"blocked_{i}" for i in range(width)]])
    out["s_by_opening"] = [row[:m].astype(np.int64) for row, m in zip(s, counts)]
    out["blocked_by_opening"] = [row[:m].astype(bool) for row, m in zip(blocked, counts)]
    return out


def run_flow_segment(
    folder: str | Path, spec: StudySpec | dict, gamma: float, item: int, packing: int, a: int, b: int
) -> int:
    """Avalanches ``a..b-1`` of the flow sequence from packing ``packing`` of ``gamma``
    through the study's opening ``item`` (:attr:`StudySpec.flows`), from the saved
    packing (``a = 0``) or from the checkpoint of the segment before; writes its
    avalanches and its checkpoint, then its record. Returns 1 if it ran, 0 if already
    done."""
    from ..flowing import flow_from
    from .flows import sequence_seed
    from .spec import item_label

    start = time.perf_counter()
    folder, spec = Path(folder), as_spec(spec)
    flows = spec.flows
    if flows is None:
        raise ValueError("this study has no flows")
    records = read_records(folder, spec.key)
    unit = flow_unit(gamma, item, packing, a, b)
    if unit_done(folder, records, unit):
        return 0
    p = spec.protocol
    # The chain and tap the packing's index stands for (as the packings table numbers them).
    replica, tap = divmod(packing, p.saves_per_replica)
    tap = p.equilibration_taps + (tap + 1) * p.save_every
    opening = spec.openings[item]
    seed = sequence_seed(p.seed, gamma, packing, opening)
    n = p.n
    if a == 0:
        # Only the packings file of the chain segment that saved it is read (and checked).
        held = next(segment_unit(gamma, replica, sa, sb) for sa, sb in spec.segments() if sa <= tap <= sb)
        table, _ = read_recorded(folder, spec, {held: records[held]} if held in records else {}, "packings", gamma)
        row = table[table["index"] == packing]
        if len(row) != 1:
            raise StudyFileError(f"{folder}: packing {packing} of gamma {gamma:g} is not saved yet")
        silo = packing_of(next(row.itertuples()), spec.scene)
        labels, out_total, jammed = np.arange(n, dtype=np.int64), 0, False
    else:
        before = next(s for s in flows.segments() if s[1] == a)
        path = flow_checkpoint_path(folder, gamma, item, packing, *before)
        state = read_flow_checkpoint(path, spec.key)
        if state["avalanche"] != a:
            raise StudyFileError(f"{path}: at avalanche {state['avalanche']}, expected {a}")
        silo = packing_of(state, spec.scene)
        labels, out_total, jammed = state["labels"], state["out_total"], state["jammed"]
    done = flow_from(
        silo, labels, a, out_total, jammed, opening, n=n, avalanches=b, model=spec.model, seed=seed,
        **flows.flow_arguments(),
    )  # fmt: skip
    out = done.avalanches.copy()
    if len(out) == 0:
        # A silo that is not refilled ran out in a segment before, or the sequence reached
        # its disks (flows.disks): this one holds no avalanche (its file and checkpoint
        # say so, so that the sequence is whole).
        from .storage import OPTIONAL_COLUMNS, SCHEMAS

        columns = [*SCHEMAS["avalanches"], *(OPTIONAL_COLUMNS["avalanches"] if isinstance(opening, tuple) else ())]
        out = pd.DataFrame({c: np.zeros(0, dtype=object) for c in columns})
    out["members"] = [np.asarray(m, dtype=np.int64) for m in out["members"]]
    by_opening = sorted(c for c in out.columns if c.startswith("s_"))
    if isinstance(opening, tuple):
        out["s_by_opening"] = [np.asarray(v, dtype=np.int64) for v in out[by_opening].to_numpy().tolist()]
    out = out.drop(columns=by_opening)
    values = {
        "gamma": gamma, "D": spec.apertures[item], "item": item_label(opening), "packing": packing,
        "replica": replica, "tap": tap, "seed": seed,
        "discharge_delta": spec.model.discharge_step, "unit": unit,
    }  # fmt: skip
    for name, value in values.items():
        out[name] = value
    path = avalanches_path(folder, gamma, item, packing, a, b)
    write_table(path, "avalanches", out, file_meta(spec))
    ended = done.packing
    # The next segment starts at avalanche b, even where a silo that is not refilled ran
    # out before it or the sequence reached its disks: the engine then runs none, and
    # the segment says so.
    state = {
        "avalanche": b, "positions": ended.positions, "supports": ended.supports,
        "radii": ended._core_radii, "labels": done.labels,
        "out_total": out_total + int(done.avalanches["s"].sum() if len(done.avalanches) else 0),
        "jammed": jammed if not len(done.avalanches) else done.avalanches["ended"].iloc[-1] == "jammed",
    }  # fmt: skip
    checkpoint = flow_checkpoint_path(folder, gamma, item, packing, a, b)
    write_flow_checkpoint(checkpoint, state, spec.key)
    record_unit(folder, unit, {path: len(out), checkpoint: 1}, spec.key, time.perf_counter() - start)
    return 1


def run_sequence(folder: str | Path, spec: StudySpec | dict, gamma: float, item: int, packing: int, *_after) -> int:
    """Every segment the flow sequence from packing ``packing`` of ``gamma`` through
    opening ``item`` still lacks, in order (a Dask task; ``_after`` are the tasks it
    waits for). Returns the number of segments run."""
    folder, spec = Path(folder), as_spec(spec)
    return sum(run_flow_segment(folder, spec, gamma, item, packing, a, b) for a, b in spec.flows.segments())


def pending(folder: Path, spec: StudySpec) -> list[tuple[tuple, int]]:
    """The units not done yet (no record, or a file of theirs missing or damaged), as
    (what, count)."""
    records = read_records(folder, spec.key)
    out = []
    for g in spec.gammas:
        for r in range(spec.protocol.replicas):
            left = sum(1 for a, b in spec.segments() if not unit_done(folder, records, segment_unit(g, r, a, b)))
            if left:
                out.append((("chain", g, r), left))
        for a, b in spec.batches():
            if not unit_done(folder, records, batch_unit(g, a, b)):
                out.append((("batch", g, a, b), 1))
        for j, i in spec.sequences():
            segments = spec.flows.segments()
            left = sum(1 for a, b in segments if not unit_done(folder, records, flow_unit(g, j, i, a, b)))
            if left:
                out.append((("flow", g, j, i), left))
    return out

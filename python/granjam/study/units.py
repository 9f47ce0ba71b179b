"""The units of work of a study, each run through the library and written atomically.

A unit is a segment of one tapping chain (``segment_taps`` taps, run by
:func:`granjam.tapping.run_segments` and ending in a checkpoint of the chain's packing
and random stream) or a batch of discharges (:func:`granjam.discharges`). Every unit's
output is a file of its own, written to a temporary name and renamed, so an interrupted
run loses at most the units in flight, and running it again skips what is done and
continues each chain from its last checkpoint, bit for bit.
"""

from __future__ import annotations

import functools
import socket
import subprocess
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from ..discharging import discharges
from ..tapping import run_segments
from .spec import StudySpec
from .storage import (
    StudyFileError,
    batch_path,
    checkpoint_path,
    packing_of,
    part_path,
    read_checkpoint,
    read_tables,
    write_checkpoint,
    write_table,
)

__all__ = ["chain_tap", "pending", "run_batch", "run_chain", "run_segment"]


@functools.lru_cache(maxsize=1)
def git_commit() -> str | None:
    """The commit granjam runs from, when it runs from a git checkout."""
    here = Path(__file__).resolve().parent
    try:
        out = subprocess.run(["git", "rev-parse", "HEAD"], cwd=here, capture_output=True, text=True, timeout=5)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() or None if out.returncode == 0 else None


def file_meta(spec: StudySpec) -> dict[str, Any]:
    """What every Parquet file of the study carries in its metadata: the study's key and
    spec (model, protocol, seeds), and who wrote it (version, commit, host)."""
    from .. import __version__

    return {
        "study_key": spec.key, "spec": spec.to_dict(), "model": spec.model.to_dict(), "granjam_version": __version__,
        "git_commit": git_commit(), "host": socket.gethostname(),
    }  # fmt: skip


def as_spec(spec: StudySpec | dict) -> StudySpec:
    """A spec, or one read from its dict (what a Dask task receives)."""
    return spec if isinstance(spec, StudySpec) else StudySpec.from_dict(spec)


def chain_tap(folder: Path, spec: StudySpec, gamma: float, replica: int) -> int:
    """The last tap chain ``replica`` of ``gamma`` has checkpointed (-1: not started)."""
    path = checkpoint_path(folder, gamma, replica)
    return read_checkpoint(path)[0] if path.exists() else -1


def run_segment(folder: Path, spec: StudySpec, gamma: float, replicas: list[int], a: int, b: int, threads: int) -> None:
    """Taps ``a..b`` of the chains ``replicas`` of ``gamma`` (all standing at tap
    ``a - 1``, or not started for ``a = 0``), in one parallel call; writes each chain's
    series and packings parts, then its checkpoint."""
    starts = []
    for r in replicas:
        if a == 0:
            starts.append((r, None))
        else:
            path = checkpoint_path(folder, gamma, r)
            state = read_checkpoint(path)
            if state[0] != a - 1:
                raise StudyFileError(f"{path}: at tap {state[0]}, expected {a - 1}")
            starts.append((r, state))
    protocol = spec.protocol
    segments = run_segments(spec.model, spec.scene, protocol, gamma, starts, threads, progress=False, until=b)
    rows = segments.series_table(gamma, protocol)
    ids = segments.saved_ids
    meta = file_meta(spec)
    for k, r in enumerate(replicas):
        mine = rows[rows["replica"] == r]
        write_table(part_path(folder, "series", gamma, r, a, b), "series", mine, meta)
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
        write_table(part_path(folder, "packings", gamma, r, a, b), "packings", packings, meta)
        tap, positions, supports, rng_state = segments.states[k]
        write_checkpoint(checkpoint_path(folder, gamma, r), tap, positions, supports, rng_state)


def run_chain(folder: str | Path, spec: StudySpec | dict, gamma: float, replica: int, threads: int = 1) -> int:
    """Every segment chain ``replica`` of ``gamma`` still lacks, in order (a Dask task).
    Returns the number of segments run."""
    folder, spec = Path(folder), as_spec(spec)
    done = chain_tap(folder, spec, gamma, replica)
    count = 0
    for a, b in spec.segments():
        if b > done:
            run_segment(folder, spec, gamma, [replica], a, b, threads)
            count += 1
    return count


def run_batch(
    folder: str | Path, spec: StudySpec | dict, gamma: float, first: int, last: int, threads: int = 1, *_after
) -> int:
    """Discharges of packings ``first..last-1`` of ``gamma`` (a Dask task; ``_after``
    are the chain tasks it waits for). Returns 1 if it ran, 0 if already done."""
    folder, spec = Path(folder), as_spec(spec)
    path = batch_path(folder, gamma, first, last)
    if path.exists():
        return 0
    table = read_tables(folder, "packings", spec.key, gamma)
    rows = table[(table["index"] >= first) & (table["index"] < last)].sort_values("index")
    if len(rows) != last - first:
        raise StudyFileError(f"{folder}: packings {first}..{last - 1} of gamma {gamma:g} are not all saved yet")
    packings = [packing_of(row, spec.scene) for row in rows.itertuples()]
    seed = spec.protocol.seed
    out = discharges(packings, spec.openings, None, spec.model, seed, threads=threads, first_packing=first)
    out["packing"] = out["packing"] + first
    out = out.merge(rows[["index", "replica", "tap"]], left_on="packing", right_on="index").drop(columns="index")
    out.insert(0, "gamma", gamma)
    out["seed"] = seed
    out["discharge_delta"] = spec.model.discharge_step
    write_table(path, "discharges", out, file_meta(spec))
    return 1


def pending(folder: Path, spec: StudySpec) -> list[tuple[tuple, int]]:
    """The units not done yet, as (what, count)."""
    out = []
    for g in spec.gammas:
        for r in range(spec.protocol.replicas):
            done = chain_tap(folder, spec, g, r)
            left = sum(1 for _, b in spec.segments() if b > done)
            if left:
                out.append((("chain", g, r), left))
        for a, b in spec.batches():
            if not batch_path(folder, g, a, b).exists():
                out.append((("batch", g, a, b), 1))
    return out

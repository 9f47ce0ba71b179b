"""Running a study: units of work, each written atomically; resume; executors.

A unit is a segment of one tapping chain (``segment_taps`` taps, ending in a
checkpoint of the chain's packing and random stream) or a batch of discharges. Every
unit's output is a file of its own, written to a temporary name and renamed, so an
interrupted run (Ctrl-C, SIGKILL, a lost node) loses at most the units in flight, and
running the same command again skips what is done and continues each chain from its
last checkpoint. The results are bit-identical to an uninterrupted run, and to
``granjam.jamming(ensemble=granjam.steady_state(...))`` with the same seed.

Executors:

- ``"local"``: this process. Each segment runs the replicas of a Γ in parallel, each
  batch its discharges, on ``threads`` threads; Ctrl-C stops it within a second.
- Dask (``client=``, a ``distributed.Client``): one task per chain (its segments in
  order) and one per discharge batch, each on ``threads_per_task`` threads, so
  several Γ and replicas run side by side on the workers. The folder must be shared by
  the workers (the same machine, or a shared file system).
"""

from __future__ import annotations

import datetime as _dt
import functools
import json
import platform
import socket
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from .. import _core
from ..discharging import discharges
from ..packing import Packing
from ..progress import progress_bar, show_progress
from ..tapping import chain_params, get_num_threads
from .spec import StudySpec
from .storage import (
    SCHEMAS,
    StudyFileError,
    atomic_write,
    read_checkpoint,
    read_table,
    write_checkpoint,
    write_table,
)

__all__ = ["Study", "load", "run_study"]


# ---------------------------------------------------------------------------
# names
# ---------------------------------------------------------------------------


def _g(gamma: float) -> str:
    return f"g{gamma:g}"


def _checkpoint(folder: Path, gamma: float, replica: int) -> Path:
    return folder / "checkpoints" / f"{_g(gamma)}_r{replica}.npz"


def _part(folder: Path, table: str, gamma: float, replica: int, a: int, b: int) -> Path:
    return folder / table / f"{_g(gamma)}_r{replica}_t{a}-{b}.parquet"


def _batch(folder: Path, gamma: float, first: int, last: int) -> Path:
    return folder / "discharges" / f"{_g(gamma)}_p{first}-{last}.parquet"


def _meta(spec: StudySpec) -> dict[str, Any]:
    """What every Parquet file of the study carries in its metadata: the study's key and
    spec (model, protocol, seeds), and who wrote it (version, commit, host)."""
    from .. import __version__

    return {
        "study_key": spec.key, "spec": spec.to_dict(), "model": spec.model.to_dict(), "granjam_version": __version__,
        "git_commit": _git_commit(), "host": socket.gethostname(),
    }  # fmt: skip


# ---------------------------------------------------------------------------
# units
# ---------------------------------------------------------------------------


def chain_tap(folder: Path, spec: StudySpec, gamma: float, replica: int) -> int:
    """The last tap chain ``replica`` of ``gamma`` has checkpointed (-1: not started)."""
    path = _checkpoint(folder, gamma, replica)
    return read_checkpoint(path)[0] if path.exists() else -1


def run_segment(folder: Path, spec: StudySpec, gamma: float, replicas: list[int], a: int, b: int, threads: int) -> None:
    """Taps ``a..b`` of the chains ``replicas`` of ``gamma`` (all standing at tap
    ``a - 1``, or not started for ``a = 0``), in one parallel call; writes each chain's
    series and packings parts, then its checkpoint."""
    protocol = spec.protocol(gamma)
    starts = []
    for r in replicas:
        if a == 0:
            starts.append((r, None))
        else:
            state = read_checkpoint(_checkpoint(folder, gamma, r))
            if state[0] != a - 1:
                raise StudyFileError(f"{_checkpoint(folder, gamma, r)}: at tap {state[0]}, expected {a - 1}")
            starts.append((r, state))
    pos, sup, ids, series, states = _core.chain_segments(
        spec.model.to_dict(), chain_params(protocol), spec.seed, starts, b, threads
    )
    rows = pd.DataFrame(series, columns=["replica", "tap", "phi", "arches", "arch_disks", "moves"])
    for c in ["replica", "tap", "arches", "arch_disks", "moves"]:
        rows[c] = rows[c].astype(np.int64)
    eq = spec.equilibration_taps
    rows.insert(0, "gamma", gamma)
    rows.insert(
        3, "phase", np.where(rows["tap"] == 0, "initial", np.where(rows["tap"] <= eq, "equilibration", "production"))
    )
    rows["arches_per_particle"] = rows["arches"] / spec.n
    rows["mean_arch_size"] = rows["arch_disks"] / rows["arches"].where(rows["arches"] > 0)
    meta = _meta(spec)
    for k, r in enumerate(replicas):
        mine = rows[rows["replica"] == r]
        write_table(_part(folder, "series", gamma, r, a, b), "series", mine, meta)
        saved = np.flatnonzero(ids[:, 0] == r)
        taps = ids[saved, 1]
        index = r * spec.saves_per_replica + (taps - eq) // spec.save_every - 1
        at = mine.set_index("tap").loc[taps]
        packings = pd.DataFrame(
            {
                "gamma": gamma, "replica": r, "tap": taps, "index": index, "seed": spec.seed,
                "phi": at["phi"].to_numpy(), "arches": at["arches"].to_numpy(),
                "arches_per_particle": at["arches_per_particle"].to_numpy(),
                "mean_arch_size": at["mean_arch_size"].to_numpy(),
                "positions": list(pos[saved].reshape(len(saved), 2 * spec.n)),
                "supports": list(sup[saved].reshape(len(saved), 2 * spec.n)),
            }
        )  # fmt: skip
        write_table(_part(folder, "packings", gamma, r, a, b), "packings", packings, meta)
        tap, positions, supports, rng_state = states[k]
        write_checkpoint(_checkpoint(folder, gamma, r), tap, positions, supports, rng_state)


def run_chain(folder: str | Path, spec: StudySpec | dict, gamma: float, replica: int, threads: int = 1) -> int:
    """Every segment chain ``replica`` of ``gamma`` still lacks, in order (a Dask task).
    Returns the number of segments run."""
    folder, spec = Path(folder), _spec(spec)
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
    folder, spec = Path(folder), _spec(spec)
    path = _batch(folder, gamma, first, last)
    if path.exists():
        return 0
    table = _packings_of(folder, spec, gamma)
    rows = table[(table["index"] >= first) & (table["index"] < last)].sort_values("index")
    if len(rows) != last - first:
        raise StudyFileError(f"{folder}: packings {first}..{last - 1} of gamma {gamma:g} are not all saved yet")
    packings = [_packing_of(row, spec.width) for row in rows.itertuples()]
    out = discharges(packings, spec.apertures, None, spec.model, spec.seed, threads=threads, first_packing=first)
    out["packing"] = out["packing"] + first
    out = out.merge(rows[["index", "replica", "tap"]], left_on="packing", right_on="index").drop(columns="index")
    out.insert(0, "gamma", gamma)
    out["seed"] = spec.seed
    out["discharge_delta"] = spec.model.discharge_step
    write_table(path, "discharges", out, _meta(spec))
    return 1


def _spec(spec: StudySpec | dict) -> StudySpec:
    return spec if isinstance(spec, StudySpec) else StudySpec.from_dict(spec)


def _packing_of(row, width: float) -> Packing:
    positions = np.asarray(row.positions, dtype=np.float64).reshape(-1, 2)
    supports = np.asarray(row.supports, dtype=np.int64).reshape(-1, 2)
    return Packing._trusted(np.ascontiguousarray(positions), np.ascontiguousarray(supports), width)


def _read_all(folder: Path, table: str, key: str, pattern: str = "*.parquet") -> pd.DataFrame:
    files = sorted((folder / table).glob(pattern))
    frames = [read_table(f, table, key) for f in files]
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame(columns=list(SCHEMAS[table]))


def _packings_of(folder: Path, spec: StudySpec, gamma: float) -> pd.DataFrame:
    return _read_all(folder, "packings", spec.key, f"{_g(gamma)}_r*.parquet")


# ---------------------------------------------------------------------------
# provenance
# ---------------------------------------------------------------------------


@functools.lru_cache(maxsize=1)
def _git_commit() -> str | None:
    here = Path(__file__).resolve().parent
    try:
        out = subprocess.run(["git", "rev-parse", "HEAD"], cwd=here, capture_output=True, text=True, timeout=5)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() or None if out.returncode == 0 else None


def _now() -> str:
    return _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")


def _open_folder(folder: Path, spec: StudySpec, session: dict[str, Any]) -> dict[str, Any]:
    """Create the study's folder, or check that it holds this very study; record the session."""
    path = folder / "study.json"
    if path.exists():
        try:
            record = json.loads(path.read_text())
            other = StudySpec.from_dict(record["spec"])
        except (ValueError, KeyError, TypeError) as exc:
            raise StudyFileError(f"{path}: not a granjam study record: {exc}") from None
        if other.key != spec.key:
            diff = "; ".join(spec.differences(other)) or "(same fields, other key)"
            raise ValueError(
                f"{folder} holds a study with other parameters ({diff}); use another folder, or rerun with its parameters"
            )
    else:
        folder.mkdir(parents=True, exist_ok=True)
        record = {"spec": spec.to_dict(), "study_key": spec.key, "sessions": []}
    record["sessions"].append(session)
    _write_record(path, record)
    return record


def _write_record(path: Path, record: dict[str, Any]) -> None:
    text = json.dumps(record, indent=1, sort_keys=True)
    atomic_write(path, lambda tmp: tmp.write_text(text))


# ---------------------------------------------------------------------------
# the run
# ---------------------------------------------------------------------------


def run_study(
    folder: str | Path,
    spec: StudySpec,
    *,
    threads: int | None = None,
    client=None,
    threads_per_task: int = 1,
    progress: bool | None = None,
    command_line: list[str] | None = None,
) -> Study:
    """Run (or resume) the study ``spec`` in ``folder`` and return it loaded.

    Parameters
    ----------
    folder : str or Path
        The study's folder: created, or resumed if it holds this study; a folder holding
        a study with other parameters is refused, naming the differences.
    spec : StudySpec
        The study.
    threads : int, optional
        Threads of the local executor (default :func:`granjam.get_num_threads`).
    client : distributed.Client, optional
        Run the units as Dask tasks on this client's workers instead.
    threads_per_task : int
        Threads each Dask task uses (1: one task per core, no oversubscription).
    progress : bool, optional
        Show a progress bar of units done (default: when stderr is a terminal).
    command_line : list of str, optional
        Recorded in the provenance (default ``sys.argv``).
    """
    if not isinstance(spec, StudySpec):
        raise TypeError(f"spec must be a StudySpec, got {type(spec).__name__}")
    from .. import __version__

    folder = Path(folder)
    threads = get_num_threads() if threads is None else int(threads)
    session = {
        "started": _now(), "finished": None, "host": socket.gethostname(), "platform": platform.platform(),
        "python": sys.version.split()[0], "granjam_version": __version__, "git_commit": _git_commit(),
        "executor": "local" if client is None else f"dask {getattr(client.scheduler, 'address', client)}",
        "threads": threads if client is None else threads_per_task,
        "workers": None if client is None else len(client.scheduler_info().get("workers", {})),
        "command_line": list(sys.argv if command_line is None else command_line),
    }  # fmt: skip
    record = _open_folder(folder, spec, session)
    for stale in folder.rglob(".*.tmp"):  # left by a killed run
        stale.unlink(missing_ok=True)
    todo = _pending(folder, spec)
    with progress_bar(spec.units(), "unit", f"study {folder.name}", show_progress(progress)) as bar:
        bar.update(spec.units() - sum(n for _, n in todo))
        if client is None:
            _run_local(folder, spec, threads, bar)
        else:
            _run_dask(folder, spec, client, threads_per_task, bar)
    session["finished"] = _now()
    record["sessions"][-1] = session
    _write_record(folder / "study.json", record)
    return load(folder)


def _pending(folder: Path, spec: StudySpec) -> list[tuple[tuple, int]]:
    """The units not done yet, as (what, count)."""
    out = []
    for g in spec.gammas:
        for r in range(spec.replicas):
            done = chain_tap(folder, spec, g, r)
            left = sum(1 for _, b in spec.segments() if b > done)
            if left:
                out.append((("chain", g, r), left))
        for a, b in spec.batches():
            if not _batch(folder, g, a, b).exists():
                out.append((("batch", g, a, b), 1))
    return out


def _run_local(folder: Path, spec: StudySpec, threads: int, bar) -> None:
    for g in spec.gammas:
        taps = {r: chain_tap(folder, spec, g, r) for r in range(spec.replicas)}
        for a, b in spec.segments():
            behind = [r for r, t in taps.items() if t < b]
            # Chains resumed at different points catch up one group at a time.
            for start in sorted({taps[r] for r in behind}):
                group = [r for r in behind if taps[r] == start]
                if start >= a - 1:
                    run_segment(folder, spec, g, group, a, b, threads)
                    for r in group:
                        taps[r] = b
                    bar.update(len(group))
        for a, b in spec.batches():
            bar.update(run_batch(folder, spec, g, a, b, threads))


def _run_dask(folder: Path, spec: StudySpec, client, threads_per_task: int, bar) -> None:
    from distributed import as_completed

    spec_dict = spec.to_dict()
    folder_s = str(folder.resolve())
    futures = {}
    for g in spec.gammas:
        chains = [
            client.submit(
                run_chain, folder_s, spec_dict, g, r, threads_per_task, pure=False, key=f"chain-{spec.key}-{g:g}-{r}"
            )
            for r in range(spec.replicas)
        ]
        for f in chains:
            futures[f] = "chain"
        for a, b in spec.batches():
            f = client.submit(
                run_batch,
                folder_s,
                spec_dict,
                g,
                a,
                b,
                threads_per_task,
                *chains,
                pure=False,
                key=f"batch-{spec.key}-{g:g}-{a}",
            )
            futures[f] = "batch"
    for f in as_completed(list(futures)):
        bar.update(f.result())


# ---------------------------------------------------------------------------
# loading
# ---------------------------------------------------------------------------


class Study:
    """A study read back from its folder (:func:`granjam.load`).

    Attributes
    ----------
    spec : StudySpec
        What the study is.
    meta : dict
        The provenance (``study.json``): the spec, its key and every session (version,
        git commit, host, executor, threads, command line, start and end).
    packings : pandas.DataFrame
        One row per saved packing: ``gamma``, ``replica``, ``tap``, ``index`` (its place
        among the Γ's packings), ``seed``, ``phi``, ``arches``, ``arches_per_particle``,
        ``mean_arch_size`` (coordinates: :meth:`packing`).
    series : pandas.DataFrame
        One row per tap of every chain.
    discharges : pandas.DataFrame
        One row per discharge: ``gamma``, ``D``, ``packing`` (index), ``replica``,
        ``tap``, ``seed``, ``s``, ``jammed``, ``k``, ``span``, ``moves``,
        ``discharge_delta``.
    """

    def __init__(
        self,
        folder: Path,
        spec: StudySpec,
        meta: dict,
        packings: pd.DataFrame,
        series: pd.DataFrame,
        discharges: pd.DataFrame,
    ):
        self.folder = folder
        self.spec = spec
        self.meta = meta
        self._packings = packings.sort_values(["gamma", "index"]).reset_index(drop=True)
        self.packings = self._packings.drop(columns=["positions", "supports"])
        self.series = series.sort_values(["gamma", "replica", "tap"]).reset_index(drop=True)
        self.discharges = discharges.sort_values(["gamma", "packing", "D"]).reset_index(drop=True)

    @property
    def model(self):
        return self.spec.model

    @property
    def complete(self) -> bool:
        """Every unit of the study is done."""
        return not _pending(self.folder, self.spec)

    def packing(self, i: int) -> Packing:
        """The :class:`granjam.Packing` of row ``i`` of :attr:`packings`."""
        return _packing_of(next(self._packings.iloc[[i]].itertuples()), self.spec.width)

    def packings_of(self, gamma: float) -> list[Packing]:
        """The saved packings of one Γ, in index order."""
        rows = self._packings[self._packings["gamma"] == gamma]
        return [_packing_of(r, self.spec.width) for r in rows.itertuples()]

    def __repr__(self) -> str:
        return (
            f"Study({str(self.folder)!r}, gammas={list(self.spec.gammas)}, packings={len(self.packings)}, "
            f"discharges={len(self.discharges)}, complete={self.complete}, model={self.spec.model!r})"
        )


def load(folder: str | Path) -> Study:
    """Read a study folder written by :func:`run_study` (``granjam reproduce``).

    Raises
    ------
    FileNotFoundError
        If ``folder`` holds no study.
    StudyFileError
        (a ValueError) for a truncated, corrupt or other-schema file, or one written by
        another study; the message names the file.
    """
    folder = Path(folder)
    path = folder / "study.json"
    if not path.exists():
        raise FileNotFoundError(f"{folder}: no study here (no study.json)")
    try:
        meta = json.loads(path.read_text())
        spec = StudySpec.from_dict(meta["spec"])
    except (ValueError, KeyError, TypeError) as exc:
        raise StudyFileError(f"{path}: not a granjam study record: {exc}") from None
    key = spec.key
    return Study(
        folder, spec, meta,
        _read_all(folder, "packings", key), _read_all(folder, "series", key), _read_all(folder, "discharges", key),
    )  # fmt: skip

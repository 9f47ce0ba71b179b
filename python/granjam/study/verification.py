"""Checking a study folder, and rebuilding its manifest from its files
(``granjam verify FOLDER [--repair]``, :func:`verify`).

The manifest (``manifest/<unit>.json``) is the study's account of its data: each record
lists the files its unit wrote, with their rows, bytes and SHA-256. When it is lost (a
copy that left out ``manifest/``, a folder cleaned by hand) or a record is damaged, the
study cannot be read, since nothing else says which files are the study's. What the
files can still prove of themselves is enough to rebuild a record for a unit:

- every file of the unit is there, under the unit's own name;
- each reads back whole: a Parquet file with its page checksums (CRC32), a checkpoint
  with its zip's CRC32, each with this study's key;
- each holds exactly what its unit writes: the series of a segment one row per tap of
  it, of that Γ and chain, each tap's phase; its packings exactly the packings the
  protocol saves in those taps (their indices, seed, N disks each), each agreeing with
  the series row of its tap; its checkpoint the chain after the segment's last tap; a
  discharge batch one row per packing of the batch and opening, of that Γ, each with the
  chain and tap its packing index stands for, the study's seed and discharge step; a
  segment of a flow sequence its avalanches in order from the segment's first (all of
  them, unless a silo that is not refilled ran out), of that Γ, opening, packing (its
  chain and tap) and sequence seed, and its checkpoint the flow at the segment's end.

A unit whose files prove all this gets its record back (marked ``rebuilt``); a unit
whose files are missing, damaged or wrong is named with the reason and left without a
record, so the study's command runs it again; a file under no unit's name (a copy) is
named and left alone. What the files cannot prove is that their values are the ones the
run computed: the lost records' SHA-256 were that proof, so a file edited by hand with
valid checksums would pass. To be sure of every bit, run the study again in a new folder
and compare.
"""

from __future__ import annotations

import datetime as _dt
import json
import os
import socket
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .lock import FolderLock
from .manifest import MANIFEST, batch_unit, check_file, digest, segment_unit
from .spec import StudySpec
from .storage import (
    StudyFileError,
    atomic_write,
    avalanches_path,
    batch_path,
    checkpoint_path,
    flow_checkpoint_path,
    flow_unit,
    part_path,
    read_checkpoint,
    read_flow_checkpoint,
    read_table,
)

__all__ = ["FolderCheck", "verify"]

DAMAGED_SUFFIX = ".damaged"
"""A damaged record is kept beside the rebuilt one, under this suffix (no longer read)."""


@dataclass
class FolderCheck:
    """What :func:`verify` found in a study folder.

    Attributes
    ----------
    folder : Path
        The study's folder.
    units : int
        Units of work the study has.
    intact : int
        Units whose record vouches for every file they wrote, unchanged.
    rebuilt : list of str
        Units without a (readable) record whose files prove what they are: their
        records were rebuilt (``repaired``), or can be by ``--repair``.
    pending : list of str
        Units with no file at all: not done; the study's command runs them.
    problems : list of str
        Each thing wrong, naming its file and what to do (a damaged or missing file,
        a damaged record, a file that cannot be proven).
    strays : list of str
        Files under no unit's name (copies, backups): never read, left alone.
    notes : list of str
        What the repair did besides rebuilding records (a damaged record kept aside).
    manifest_lost : bool
        The folder had no ``manifest/`` folder.
    legacy : bool
        A study of granjam 0.1 (no manifest ever): nothing to check against.
    repaired : bool
        Records were rebuilt (``repair=True``).
    """

    folder: Path
    units: int = 0
    intact: int = 0
    rebuilt: list[str] = field(default_factory=list)
    pending: list[str] = field(default_factory=list)
    problems: list[str] = field(default_factory=list)
    strays: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    manifest_lost: bool = False
    legacy: bool = False
    repaired: bool = False

    @property
    def sound(self) -> bool:
        """Every record that is there vouches for its files, and nothing is left to
        rebuild: :func:`granjam.load` reads the folder (perhaps incomplete: the study's
        command runs what is pending)."""
        return not self.legacy and not self.problems and (self.repaired or not self.rebuilt)

    def lines(self) -> list[str]:
        """The report, as ``granjam verify`` prints it."""
        folder = self.folder
        if self.legacy:
            return [
                f"{folder}: a study of granjam 0.1 (written before manifests): its files cannot be checked; "
                "granjam.load reads them as they are"
            ]
        out = []
        if self.manifest_lost:
            out.append(f"{folder}: its {MANIFEST}/ folder (the records of the units done) is missing")
        out.append(f"{folder}: {self.intact} of {self.units} units recorded with their files intact")
        if self.rebuilt:
            verb = "rebuilt from their files" if self.repaired else "can be rebuilt from their files (--repair)"
            out.append(f"  {len(self.rebuilt)} unit record(s) {verb}: {_some(self.rebuilt)}")
        if self.pending:
            out.append(f"  {len(self.pending)} unit(s) not done: {_some(self.pending)}")
        for line in self.notes + self.problems:
            out.append(f"  {line}")
        if self.strays:
            out.append(f"  {len(self.strays)} file(s) under no unit's name, never read: {_some(self.strays)}")
        rerun = f"granjam reproduce --config {folder / 'study.toml'} --out {folder}"
        if self.rebuilt and not self.repaired:
            out.append(f"to rebuild the records: granjam verify {folder} --repair; then {rerun}")
        elif self.pending or self.problems:
            out.append(f"to complete the study: {rerun} (it runs every unit not done, or not intact, again)")
        else:
            out.append("the study is complete and intact")
        return out


def _some(names: list[str], count: int = 6) -> str:
    return ", ".join(names[:count]) + (f" and {len(names) - count} more" if len(names) > count else "")


# -- what a unit's files prove --------------------------------------------------------


class _Unproven(Exception):
    """A file of a unit that does not prove what it is (the message says why)."""


def _expect(condition: bool, path: Path, what: str) -> None:
    if not condition:
        raise _Unproven(f"{path}: {what}")


def _read(path: Path, table: str, key: str):
    try:
        return read_table(path, table, key)
    except StudyFileError as exc:
        raise _Unproven(str(exc)) from None


def _saved_taps(spec: StudySpec, a: int, b: int) -> list[int]:
    p = spec.protocol
    return [t for t in range(a, b + 1) if t > p.equilibration_taps and (t - p.equilibration_taps) % p.save_every == 0]


def _prove_segment(folder: Path, spec: StudySpec, gamma: float, r: int, a: int, b: int) -> dict[Path, int]:
    """The files of segment ``a..b`` of chain ``r`` of ``gamma`` and their rows, if they
    prove what they are (else :class:`_Unproven`)."""
    p, key = spec.protocol, spec.key
    series_path = part_path(folder, "series", gamma, r, a, b)
    packings_path = part_path(folder, "packings", gamma, r, a, b)
    state_path = checkpoint_path(folder, gamma, r, b)

    series = _read(series_path, "series", key)
    taps = list(range(a, b + 1))
    _expect(len(series) == len(taps), series_path, f"{len(series)} rows, its segment has {len(taps)} taps")
    _expect(
        (series["gamma"] == gamma).all() and (series["replica"] == r).all(),
        series_path,
        f"rows of another Γ or chain than Γ = {gamma:g}, chain {r}",
    )
    _expect(series["tap"].tolist() == taps, series_path, f"not the taps {a}..{b} in order")
    _expect(series["phase"].tolist() == [p.phase(t) for t in taps], series_path, "a tap of the wrong phase")

    packings = _read(packings_path, "packings", key)
    saved = _saved_taps(spec, a, b)
    _expect(packings["tap"].tolist() == saved, packings_path, f"the packings of taps {packings['tap'].tolist()}, "
            f"the protocol saves those of taps {saved}")  # fmt: skip
    index = [r * p.saves_per_replica + (t - p.equilibration_taps) // p.save_every - 1 for t in saved]
    _expect(
        (packings["gamma"] == gamma).all() and (packings["replica"] == r).all() and packings["index"].tolist() == index,
        packings_path,
        f"not the packings {index} of Γ = {gamma:g}, chain {r}",
    )
    _expect((packings["seed"] == p.seed).all(), packings_path, f"a seed other than the study's {p.seed}")
    at = series.set_index("tap").loc[saved]
    for column in ("phi", "arches", "arches_per_particle", "mean_arch_size"):
        _expect(
            np.array_equal(packings[column].to_numpy(), at[column].to_numpy(), equal_nan=True),
            packings_path,
            f"its {column} differs from the series of the same taps ({series_path.name})",
        )
    for column in ("positions", "supports"):
        _expect(all(len(v) == 2 * p.n for v in packings[column]), packings_path, f"{column} not of {p.n} disks")
    if p.radii is not None:
        _expect(
            "radii" in packings and all(np.array_equal(v, p.radii) for v in packings["radii"]),
            packings_path,
            "radii other than the protocol's",
        )
    else:
        _expect("radii" not in packings, packings_path, "radii in a study of equal disks")

    try:
        tap, positions, supports, _ = read_checkpoint(state_path, key)
    except StudyFileError as exc:
        raise _Unproven(str(exc)) from None
    _expect(tap == b, state_path, f"the chain at tap {tap}, its segment ends at tap {b}")
    _expect(positions.shape == (p.n, 2) and supports.shape == (p.n, 2), state_path, f"not a chain of {p.n} disks")
    if saved and saved[-1] == b:
        # The packing saved at the segment's last tap is where the chain stands.
        last = packings.iloc[-1]
        _expect(
            np.array_equal(np.asarray(last["positions"]), positions.ravel())
            and np.array_equal(np.asarray(last["supports"]), supports.ravel()),
            state_path,
            f"not the packing saved at tap {b} ({packings_path.name})",
        )
    return {series_path: len(series), packings_path: len(packings), state_path: 1}


def _prove_batch(folder: Path, spec: StudySpec, gamma: float, first: int, last: int) -> dict[Path, int]:
    """The discharges file of packings ``first..last-1`` of ``gamma`` and its rows, if it
    proves what it is (else :class:`_Unproven`)."""
    p = spec.protocol
    path = batch_path(folder, gamma, first, last)
    frame = _read(path, "discharges", spec.key)
    items = len(spec.openings)
    rows = (last - first) * items
    _expect(len(frame) == rows, path, f"{len(frame)} rows, its batch has {rows} ({last - first} packings × {items})")
    _expect((frame["gamma"] == gamma).all(), path, f"rows of another Γ than {gamma:g}")
    packing = frame["packing"].to_numpy()
    counts = {int(k): int(n) for k, n in zip(*np.unique(packing, return_counts=True))}
    _expect(
        counts == {i: items for i in range(first, last)}, path, f"not the packings {first}..{last - 1}, {items} each"
    )
    saves = p.saves_per_replica
    _expect(
        (frame["replica"].to_numpy() == packing // saves).all()
        and (frame["tap"].to_numpy() == p.equilibration_taps + (packing % saves + 1) * p.save_every).all(),
        path,
        "a packing's chain or tap is not the one its index stands for",
    )
    _expect((frame["seed"] == p.seed).all(), path, f"a seed other than the study's {p.seed}")
    _expect((frame["discharge_delta"] == spec.model.discharge_step).all(), path, "another discharge step")
    if not spec.has_groups:
        widths = sorted(spec.apertures)
        for i in range(first, last):
            _expect(
                sorted(frame.loc[packing == i, "D"].tolist()) == widths,
                path,
                f"packing {i} not discharged through each opening {widths} once",
            )
    return {path: len(frame)}


def _prove_flow(
    folder: Path, spec: StudySpec, gamma: float, item: int, packing: int, a: int, b: int
) -> dict[Path, int]:
    """The avalanches and checkpoint of segment ``a..b-1`` of a flow sequence and their
    rows, if they prove what they are (else :class:`_Unproven`)."""
    from .flows import sequence_seed
    from .spec import item_label

    p, opening = spec.protocol, spec.openings[item]
    path = avalanches_path(folder, gamma, item, packing, a, b)
    state_path = flow_checkpoint_path(folder, gamma, item, packing, a, b)
    frame = _read(path, "avalanches", spec.key)
    rows = len(frame)
    _expect(frame["avalanche"].tolist() == list(range(a, a + rows)) and rows <= b - a, path,
            f"not the avalanches {a}..{b - 1} in order")  # fmt: skip
    saves = p.saves_per_replica
    _expect(
        (frame["gamma"] == gamma).all() and (frame["item"] == item_label(opening)).all()
        and (frame["packing"] == packing).all() and (frame["replica"] == packing // saves).all()
        and (frame["tap"] == p.equilibration_taps + (packing % saves + 1) * p.save_every).all(),
        path,
        f"rows of another Γ, opening or packing than Γ = {gamma:g}, {item_label(opening)}, packing {packing}",
    )  # fmt: skip
    seed = sequence_seed(p.seed, gamma, packing, opening)
    _expect((frame["seed"] == seed).all(), path, f"a seed other than the sequence's {seed}")
    _expect((frame["unit"] == flow_unit(gamma, item, packing, a, b)).all(), path, "rows of another unit")
    _expect((frame["discharge_delta"] == spec.model.discharge_step).all(), path, "another discharge step")
    try:
        state = read_flow_checkpoint(state_path, spec.key)
    except StudyFileError as exc:
        raise _Unproven(str(exc)) from None
    # A short segment: a silo not refilled ran out, or the sequence reached its disks out.
    ran_out = spec.flows.refill == "none" and (rows == 0 or frame["ended"].iloc[-1] == "ran_out")
    stopped = spec.flows.disks is not None and state["out_total"] >= spec.flows.disks
    _expect(
        rows == b - a or ran_out or stopped,
        path,
        f"{rows} avalanches, its segment has {b - a} (and the silo did not run out, nor reach its disks)",
    )
    _expect(state["avalanche"] == b, state_path, f"the flow at avalanche {state['avalanche']}, its segment ends at {b}")
    _expect(len(state["labels"]) <= p.n and (state["labels"] < p.n).all(), state_path, f"not a flow of {p.n} disks")
    return {path: rows, state_path: 1}


def _unit_files(folder: Path, spec: StudySpec) -> dict[str, tuple[list[Path], Any]]:
    """Every unit of the study: its files and how to prove them."""
    out = {}
    for g in spec.gammas:
        for r in range(spec.protocol.replicas):
            for a, b in spec.segments():
                files = [
                    part_path(folder, "series", g, r, a, b),
                    part_path(folder, "packings", g, r, a, b),
                    checkpoint_path(folder, g, r, b),
                ]
                out[segment_unit(g, r, a, b)] = (
                    files,
                    lambda g=g, r=r, a=a, b=b: _prove_segment(folder, spec, g, r, a, b),
                )
        for a, b in spec.batches():
            out[batch_unit(g, a, b)] = (
                [batch_path(folder, g, a, b)],
                lambda g=g, a=a, b=b: _prove_batch(folder, spec, g, a, b),
            )
        for j, i in spec.sequences():
            for a, b in spec.flows.segments():
                out[flow_unit(g, j, i, a, b)] = (
                    [avalanches_path(folder, g, j, i, a, b), flow_checkpoint_path(folder, g, j, i, a, b)],
                    lambda g=g, j=j, i=i, a=a, b=b: _prove_flow(folder, spec, g, j, i, a, b),
                )
    return out


# -- the check -------------------------------------------------------------------------


def _records(folder: Path, key: str, check: FolderCheck) -> tuple[dict[str, dict], dict[str, str]]:
    """The readable records of this study by unit, and the damaged ones (unit: why);
    records of another study are problems, copies of a record strays."""
    records, damaged = {}, {}
    for path in sorted((folder / MANIFEST).glob("*.json")):
        try:
            record = json.loads(path.read_text())
            files = record["files"]
            if not (
                isinstance(files, dict)
                and all(isinstance(e, dict) and {"rows", "bytes", "sha256"} <= set(e) for e in files.values())
            ):
                raise TypeError("its files are not listed as expected")
        except (OSError, ValueError, KeyError, TypeError, RecursionError) as exc:
            damaged[path.stem] = f"{type(exc).__name__}: {exc}"
            continue
        if record.get("study_key") != key:
            check.problems.append(
                f"{path}: a record of another study (key {record.get('study_key')!r}, this study {key!r}); move it "
                "out of this folder with that study's files"
            )
        elif record.get("unit") != path.stem:
            check.strays.append(str(path.relative_to(folder)))
        else:
            records[path.stem] = record
    return records, damaged


def verify(folder: str | Path, repair: bool = False) -> FolderCheck:
    """Check every file of a study folder against its manifest, and what the files prove
    where there is no record (the manifest lost, a record damaged); with ``repair``,
    rebuild the records the files prove.

    Nothing but the manifest is ever written: a file that cannot be proven is named and
    left for the study's command to rebuild, a damaged record kept as
    ``<unit>.json.damaged``. The folder is locked while it is repaired.

    Parameters
    ----------
    folder : str or Path
        The study's folder.
    repair : bool
        Rebuild the records of the units whose files prove what they are.

    Returns
    -------
    FolderCheck
        What was found (and rebuilt); ``.lines()`` is the report.

    Raises
    ------
    FileNotFoundError
        If ``folder`` holds no study.
    StudyFileError
        (a ValueError) if its ``study.json`` is damaged, or another run is writing it.
    """
    from .results import read_study_record, written_before_manifests

    folder = Path(folder)
    meta = read_study_record(folder)
    spec = StudySpec.from_dict(meta["spec"])
    check = FolderCheck(folder, units=spec.units())
    manifest = folder / MANIFEST
    if not manifest.is_dir():
        if written_before_manifests(folder, meta):
            check.legacy = True
            return check
        if manifest.exists():
            check.problems.append(
                f"{manifest}: not a folder (the manifest is a folder of records); move it away, then rerun "
                f"granjam verify {folder} --repair"
            )
            return check
        check.manifest_lost = True
    lock = FolderLock(folder)
    if repair:
        lock.acquire()
    else:
        lock.check()
    try:
        _check(folder, spec, check, repair)
    finally:
        lock.release()
    return check


def _check(folder: Path, spec: StudySpec, check: FolderCheck, repair: bool) -> None:
    records, damaged = _records(folder, spec.key, check) if not check.manifest_lost else ({}, {})
    units = _unit_files(folder, spec)
    proven: dict[str, dict[Path, int]] = {}
    for unit, (files, prove) in units.items():
        record = records.get(unit)
        if record is not None:
            bad = [(rel, check_file(folder, rel, e)) for rel, e in sorted(record["files"].items())]
            bad = [(rel, why) for rel, why in bad if why is not None]
            if not bad:
                check.intact += 1
            for rel, why in bad:
                check.problems.append(
                    f"{folder / rel}: {why} (unit {unit}); the study's command runs the unit again and rewrites it"
                )
            continue
        if unit in damaged:
            path = folder / MANIFEST / f"{unit}.json"
            if repair:
                check.notes.append(f"{path}: a damaged record ({damaged[unit]}), kept as {path.name}{DAMAGED_SUFFIX}")
            else:
                check.problems.append(
                    f"{path}: a damaged record ({damaged[unit]}); granjam verify {folder} --repair keeps it aside as "
                    f"{path.name}{DAMAGED_SUFFIX} and rebuilds it from the unit's files if they prove it"
                )
        present = [f for f in files if f.exists()]
        if not present:
            check.pending.append(unit)
            continue
        if len(present) < len(files):
            missing = ", ".join(str(f.relative_to(folder)) for f in files if f not in present)
            check.problems.append(
                f"unit {unit}: {missing} missing, so its other files cannot be vouched for; the study's command runs "
                "the unit again"
            )
            continue
        try:
            proven[unit] = prove()
        except _Unproven as exc:
            check.problems.append(
                f"{exc}: cannot be proven the unit's (unit {unit}); the study's command runs it again"
            )
    for stem in sorted(set(damaged) - set(units)):
        path = folder / MANIFEST / f"{stem}.json"
        if repair:
            check.notes.append(
                f"{path}: damaged, and no unit of this study's name; kept as {path.name}{DAMAGED_SUFFIX}"
            )
        else:
            check.problems.append(
                f"{path}: damaged ({damaged[stem]}), and no unit of this study's name; granjam verify {folder} "
                f"--repair keeps it aside as {path.name}{DAMAGED_SUFFIX}"
            )
    check.rebuilt = sorted(proven)
    known = {str(f.relative_to(folder)) for files, _ in units.values() for f in files}
    for sub in ("series", "packings", "discharges", "checkpoints", "avalanches", "flows"):
        for path in sorted((folder / sub).glob("*")):
            relative = str(path.relative_to(folder))
            if path.is_file() and not path.name.startswith(".") and relative not in known:
                check.strays.append(relative)
    if repair and (proven or damaged):
        _repair(folder, spec, proven, damaged)
        check.repaired = True


def _repair(folder: Path, spec: StudySpec, proven: dict[str, dict[Path, int]], damaged: dict[str, str]) -> None:
    manifest = folder / MANIFEST
    manifest.mkdir(exist_ok=True)
    for unit in damaged:
        path = manifest / f"{unit}.json"
        os.replace(path, path.with_name(path.name + DAMAGED_SUFFIX))
    now = _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="milliseconds")
    for unit, files in proven.items():
        entries = {
            str(path.relative_to(folder)): {"rows": int(rows), "bytes": path.stat().st_size, "sha256": digest(path)}
            for path, rows in files.items()
        }
        record = {
            "study_key": spec.key, "unit": unit, "files": entries, "host": socket.gethostname(), "pid": os.getpid(),
            "recorded": now, "seconds": None,
            "rebuilt": "from its files by granjam verify --repair: checksums, study key, name and rows proven; "
            "the original SHA-256 was lost with the record",
        }  # fmt: skip
        text = json.dumps(record, indent=1, sort_keys=True)
        atomic_write(manifest / f"{unit}.json", lambda tmp, text=text: tmp.write_text(text))
    line = (
        f"{_dt.datetime.now(_dt.timezone.utc).isoformat(timespec='seconds')} repair on {socket.gethostname()} pid "
        f"{os.getpid()}: {len(proven)} unit record(s) rebuilt from their files"
        + (f", {len(damaged)} damaged record(s) kept as *.json{DAMAGED_SUFFIX}" if damaged else "")
        + " (granjam verify --repair)\n"
    )
    try:
        with open(folder / "study.log", "a") as log:
            log.write(line)
    except OSError as exc:
        raise OSError(exc.errno, f"cannot be written ({exc.strerror})", str(folder / "study.log")) from None

"""How a study is stored: one folder, Parquet tables written unit by unit, each file
written atomically, and a ``study.json`` of provenance.

Layout of a study folder (every file is written to a temporary name and renamed)::

    study.json                      the spec and the provenance of every session
    manifest/<unit>.json            one record per unit done: each file it wrote, its rows,
                                    bytes and SHA-256 (granjam.study.manifest)
    .granjam.lock                   flock-ed by the one run writing the folder (its host, pid, start)
    checkpoints/g<Γ>_r<R>_t<b>.npz  where chain R of Γ stands after tap b: tap, positions,
                                    supports, rng_state, study_key (plain arrays;
                                    np.load(allow_pickle=False))
    series/g<Γ>_r<R>_t<a>-<b>.parquet      one row per tap a..b of the chain
    packings/g<Γ>_r<R>_t<a>-<b>.parquet    one row per packing saved in taps a..b
    discharges/g<Γ>_p<i>-<j>.parquet       one row per discharge of packings i..j-1
    avalanches/g<Γ>_f<j>_p<i>_a<a>-<b>.parquet   avalanches a..b-1 of the flow sequence from
                                    packing i of Γ through opening (item) j (a study with flows)
    flows/g<Γ>_f<j>_p<i>_a<a>-<b>.npz       where that sequence stands after avalanche b-1:
                                    avalanche (the next one's index), positions, supports,
                                    radii, labels, out_total, jammed, study_key

The packings table holds the coordinates and supports of each saved packing as list
columns (``positions``: 2N float64 x0, y0, x1, y1, ...; ``supports``: 2N int64 support
codes, :data:`granjam.NONE` etc.; and, among disks of several sizes, ``radii``: N float64),
so a study loads without pickle. Every Parquet file
carries the study's key and granjam's version in its schema metadata (``granjam``), and
is written with page checksums, verified on every read. Temporary files end in
``.<pid>.granjam-tmp``; files take the mode the umask gives, as any file the user makes.
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

__all__ = [
    "OPTIONAL_COLUMNS",
    "SCHEMAS",
    "StudyFileError",
    "atomic_write",
    "avalanches_path",
    "batch_path",
    "checkpoint_path",
    "flow_checkpoint_path",
    "flow_unit",
    "packing_of",
    "part_path",
    "read_checkpoint",
    "read_flow_checkpoint",
    "read_table",
    "read_tables",
    "write_checkpoint",
    "write_flow_checkpoint",
    "write_table",
]

SCHEMAS: dict[str, dict[str, str]] = {
    "series": {
        "gamma": "double", "replica": "int64", "tap": "int64", "phase": "string", "phi": "double",
        "arches": "int64", "arches_per_particle": "double", "mean_arch_size": "double", "moves": "int64",
    },
    "packings": {
        "gamma": "double", "replica": "int64", "tap": "int64", "index": "int64", "seed": "int64", "phi": "double",
        "arches": "int64", "arches_per_particle": "double", "mean_arch_size": "double",
        "positions": "list<double>", "supports": "list<int64>",
    },
    "discharges": {
        "gamma": "double", "D": "double", "packing": "int64", "replica": "int64", "tap": "int64", "seed": "int64",
        "s": "int64", "jammed": "bool", "k": "int64", "span": "double", "moves": "int64", "discharge_delta": "double",
    },
    "avalanches": {
        "gamma": "double", "D": "double", "item": "string", "packing": "int64", "replica": "int64", "tap": "int64",
        "seed": "int64", "avalanche": "int64", "s": "int64", "sweeps": "int64", "time": "double",
        "last_exit": "int64", "inside": "int64", "removed": "int64", "ended": "string", "k": "int64",
        "span": "double", "reach": "double", "members": "list<int64>", "opening": "int64", "moves": "int64",
        "discharge_delta": "double", "unit": "string",
    },
}  # fmt: skip
"""The columns of each table and their Arrow types: anything else is refused on load."""

OPTIONAL_COLUMNS: dict[str, dict[str, str]] = {
    "packings": {"radii": "list<double>"},
    "discharges": {"openings": "string", "s_by_opening": "list<int64>", "blocked_by_opening": "list<bool>"},
    "avalanches": {"s_by_opening": "list<int64>"},
}
"""Columns a table has only in some studies: ``radii`` (N float64, each disk's radius) in
the packings of a study of disks of several sizes (``Protocol.sizes``; a packings table
without it holds equal disks of diameter 1, as every study recorded before sizes did); and
in the discharges of a study some of whose items open several openings at once, the
item's name (``openings``: ``"D@centre"`` joined by ``"+"``, left to right), the disks
out by each of its openings and whether each is blocked (``D`` is then the openings'
common width, NaN when they differ; ``jammed`` means every opening is blocked); and in
the avalanches of a study of such items, the disks out of each avalanche by each opening."""


def gamma_name(gamma: float) -> str:
    """Γ in a file name, losslessly: the short form studies have always used (``g0.173``,
    ``g1``) where it reads back as the same float, else the shortest repr that does
    (``g1.0000001``), so two Γ never share a name."""
    short = f"{gamma:g}"
    return f"g{short}" if float(short) == gamma else f"g{gamma!r}"


def checkpoint_path(folder: Path, gamma: float, replica: int, tap: int) -> Path:
    """Where chain ``replica`` of ``gamma`` stands after tap ``tap`` (one checkpoint per
    segment, so that any one segment can be rebuilt from the one before it)."""
    return folder / "checkpoints" / f"{gamma_name(gamma)}_r{replica}_t{tap}.npz"


def part_path(folder: Path, table: str, gamma: float, replica: int, a: int, b: int) -> Path:
    """The ``series`` or ``packings`` part of taps ``a..b`` of chain ``replica`` of ``gamma``."""
    return folder / table / f"{gamma_name(gamma)}_r{replica}_t{a}-{b}.parquet"


def batch_path(folder: Path, gamma: float, first: int, last: int) -> Path:
    """The discharges of packings ``first..last-1`` of ``gamma``."""
    return folder / "discharges" / f"{gamma_name(gamma)}_p{first}-{last}.parquet"


def flow_unit(gamma: float, item: int, packing: int, a: int, b: int) -> str:
    """The name of the unit of avalanches ``a..b-1`` of the flow sequence from packing
    ``packing`` of ``gamma`` through the study's opening (item) ``item``."""
    return f"{gamma_name(gamma)}_f{item}_p{packing}_a{a}-{b}"


def avalanches_path(folder: Path, gamma: float, item: int, packing: int, a: int, b: int) -> Path:
    """The avalanches of one segment of a flow sequence (:func:`flow_unit`)."""
    return folder / "avalanches" / f"{flow_unit(gamma, item, packing, a, b)}.parquet"


def flow_checkpoint_path(folder: Path, gamma: float, item: int, packing: int, a: int, b: int) -> Path:
    """Where a flow sequence stands after the segment ``a..b-1`` (:func:`flow_unit`)."""
    return folder / "flows" / f"{flow_unit(gamma, item, packing, a, b)}.npz"


class StudyFileError(ValueError):
    """A study file that cannot be used: truncated, corrupt, of another schema or of
    another study. The message names the file and the problem."""


def rerun_command(folder: Path) -> str:
    """The command that resumes the study in ``folder``, as its messages say it."""
    if (folder / "study.toml").is_file():
        return f"granjam reproduce --config {folder / 'study.toml'} --out {folder}"
    return f"the study's command (granjam reproduce --out {folder} with the options it was run with)"


TMP_SUFFIX = ".granjam-tmp"
"""How granjam's temporary files end (``.<name>.<random>.<pid>.granjam-tmp``): a run
removes only these, never a user's own ``.tmp`` files."""


def _file_mode() -> int:
    # The mode a new file gets from the umask (os.umask can only be read by setting it).
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


def atomic_write(path: Path, write) -> None:
    """Call ``write(tmp_path)`` and rename the result onto ``path`` (same folder), so a
    reader never sees a half-written file; the file takes the umask's mode."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=f".{os.getpid()}{TMP_SUFFIX}", dir=path.parent)
    except PermissionError as exc:
        raise StudyFileError(f"{path.parent}: cannot write here ({exc.strerror})") from None
    except OSError as exc:
        raise OSError(exc.errno, f"cannot write {path.name} here ({exc.strerror or exc})", str(path.parent)) from None
    os.close(fd)
    try:
        write(Path(tmp))
        os.chmod(tmp, _file_mode())
        os.replace(tmp, path)
    except OSError as exc:
        Path(tmp).unlink(missing_ok=True)
        # A full disk or a file size limit: the message names the file, not the temporary.
        raise OSError(exc.errno, f"cannot be written ({exc.strerror or exc})", str(path)) from None
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _arrow_schema(table: str, meta: dict[str, Any], optional: tuple[str, ...] = ()):
    import pyarrow as pa

    types = {
        "double": pa.float64(), "int64": pa.int64(), "string": pa.string(), "bool": pa.bool_(),
        "list<double>": pa.list_(pa.float64()), "list<int64>": pa.list_(pa.int64()),
        "list<bool>": pa.list_(pa.bool_()),
    }  # fmt: skip
    columns = {**SCHEMAS[table], **{name: OPTIONAL_COLUMNS[table][name] for name in optional}}
    fields = [pa.field(name, types[t]) for name, t in columns.items()]
    return pa.schema(fields, metadata={"granjam": json.dumps(meta, sort_keys=True)})


def write_table(path: Path, table: str, frame: pd.DataFrame, meta: dict[str, Any]) -> None:
    """Write ``frame`` (the columns of ``SCHEMAS[table]``, and those of
    :data:`OPTIONAL_COLUMNS` it has) to ``path`` atomically."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    optional = tuple(name for name in OPTIONAL_COLUMNS.get(table, {}) if name in frame.columns)
    schema = _arrow_schema(table, meta, optional)
    columns = []
    for f in schema:
        values = frame[f.name]
        if pa.types.is_list(f.type):
            columns.append(pa.array([np.asarray(v) for v in values], type=f.type))
        else:
            columns.append(pa.array(values.to_numpy(), type=f.type, from_pandas=True))
    arrow = pa.Table.from_arrays(columns, schema=schema)
    atomic_write(path, lambda tmp: pq.write_table(arrow, tmp, write_page_checksum=True))


def read_table(path: Path, table: str, key: str | None = None) -> pd.DataFrame:
    """Read one Parquet file of ``table``; refuse it, naming the file, if it is not
    readable, has other columns, or belongs to another study (``key``)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    try:
        arrow = pq.read_table(path, page_checksum_verification=True)
    except (pa.ArrowException, OSError) as exc:
        raise StudyFileError(f"{path}: not a readable Parquet file (truncated or corrupt?): {exc}") from None
    got = {f.name: f.type for f in arrow.schema}
    optional = tuple(name for name in OPTIONAL_COLUMNS.get(table, {}) if name in got)
    expected = _arrow_schema(table, {}, optional)
    want = {f.name: f.type for f in expected}
    if got != want:
        missing, extra = sorted(set(want) - set(got)), sorted(set(got) - set(want))
        wrong = sorted(n for n in set(want) & set(got) if want[n] != got[n])
        raise StudyFileError(
            f"{path}: not a granjam {table} table (missing {missing}, unexpected {extra}, wrong types {wrong})"
        )
    try:
        meta = json.loads((arrow.schema.metadata or {}).get(b"granjam", b"{}"))
        if not isinstance(meta, dict):
            raise TypeError(f"a JSON {type(meta).__name__}")
    except (ValueError, TypeError, RecursionError) as exc:
        # The footer is not covered by the page checksums: a flip there lands here.
        raise StudyFileError(
            f"{path}: its granjam metadata is damaged ({type(exc).__name__}: {' '.join(str(exc).split())})"
        ) from None
    if key is not None and meta.get("study_key") != key:
        raise StudyFileError(f"{path}: written by another study (key {meta.get('study_key')!r}, this study {key!r})")
    return arrow.to_pandas()


def write_checkpoint(
    path: Path, tap: int, positions: np.ndarray, supports: np.ndarray, rng_state: int, key: str
) -> None:
    """Where a chain stands, as plain arrays with the study's key, written atomically."""

    def write(tmp: Path) -> None:
        with open(tmp, "wb") as f:
            np.savez(
                f, tap=np.int64(tap), positions=positions, supports=supports, rng_state=np.uint64(rng_state),
                study_key=np.array(key),
            )  # fmt: skip

    atomic_write(path, write)


def read_checkpoint(path: Path, key: str | None = None) -> tuple[int, np.ndarray, np.ndarray, int]:
    """``(tap, positions, supports, rng_state)`` of a checkpoint. A damaged file (a zip
    whose CRC fails, a truncated or foreign one) or one of another study (``key``) is a
    :class:`StudyFileError` naming it."""
    try:
        # The file opened here, not by np.load, which leaves it open when the zip is damaged.
        with open(path, "rb") as f, np.load(f, allow_pickle=False) as data:
            if key is not None and str(data["study_key"]) != key:
                raise StudyFileError(
                    f"{path}: a checkpoint of another study (key {str(data['study_key'])!r}, this study {key!r})"
                )
            return (
                int(data["tap"]),
                np.ascontiguousarray(data["positions"], dtype=np.float64),
                np.ascontiguousarray(data["supports"], dtype=np.int64),
                int(data["rng_state"]),
            )
    except StudyFileError:
        raise
    except Exception as exc:  # zipfile.BadZipFile, a CRC error, EOFError, KeyError, ValueError, OSError
        raise StudyFileError(f"{path}: not a readable chain checkpoint ({type(exc).__name__}: {exc})") from None


FLOW_STATE = ("avalanche", "positions", "supports", "radii", "labels", "out_total", "jammed")
"""What a flow checkpoint holds (besides the study's key): the index of the next
avalanche, the silo (positions, supports, radii: empty for disks of diameter 1), each
disk's label, the disks out so far and whether the last avalanche jammed."""


def write_flow_checkpoint(path: Path, state: dict[str, Any], key: str) -> None:
    """Where a flow sequence stands (:data:`FLOW_STATE`), as plain arrays with the study's
    key, written atomically."""

    def write(tmp: Path) -> None:
        with open(tmp, "wb") as f:
            np.savez(
                f, avalanche=np.int64(state["avalanche"]), positions=state["positions"], supports=state["supports"],
                radii=np.zeros(0) if state["radii"] is None else state["radii"], labels=state["labels"],
                out_total=np.int64(state["out_total"]), jammed=np.bool_(state["jammed"]), study_key=np.array(key),
            )  # fmt: skip

    atomic_write(path, write)


def read_flow_checkpoint(path: Path, key: str | None = None) -> dict[str, Any]:
    """A flow checkpoint's :data:`FLOW_STATE` (``radii`` None for disks of diameter 1). A
    damaged file, a foreign one or one of another study (``key``) is a
    :class:`StudyFileError` naming it."""
    try:
        with open(path, "rb") as f, np.load(f, allow_pickle=False) as data:
            if key is not None and str(data["study_key"]) != key:
                raise StudyFileError(
                    f"{path}: a flow checkpoint of another study (key {str(data['study_key'])!r}, this study {key!r})"
                )
            radii = np.ascontiguousarray(data["radii"], dtype=np.float64)
            state = {
                "avalanche": int(data["avalanche"]),
                "positions": np.ascontiguousarray(data["positions"], dtype=np.float64).reshape(-1, 2),
                "supports": np.ascontiguousarray(data["supports"], dtype=np.int64).reshape(-1, 2),
                "radii": radii if len(radii) else None,
                "labels": np.ascontiguousarray(data["labels"], dtype=np.int64),
                "out_total": int(data["out_total"]),
                "jammed": bool(data["jammed"]),
            }
    except StudyFileError:
        raise
    except Exception as exc:  # zipfile.BadZipFile, a CRC error, EOFError, KeyError, ValueError, OSError
        raise StudyFileError(f"{path}: not a readable flow checkpoint ({type(exc).__name__}: {exc})") from None
    n = len(state["positions"])
    if len(state["labels"]) != n or (state["radii"] is not None and len(state["radii"]) != n):
        raise StudyFileError(f"{path}: a flow checkpoint of {n} disks with {len(state['labels'])} labels")
    return state


def read_tables(folder: Path, table: str, key: str | None = None, gamma: float | None = None) -> pd.DataFrame:
    """Every file of ``table`` (``"series"``, ``"packings"``, ``"discharges"`` or ``"avalanches"``) in a
    study folder, concatenated (of one Γ with ``gamma``); each file is checked as
    :func:`read_table` checks it. The public reader for tools that need the raw tables
    (coordinates included); :func:`granjam.load` is the usual way in."""
    if table not in SCHEMAS:
        raise ValueError(f"table must be one of {tuple(SCHEMAS)}, got {table!r}")
    pattern = "*.parquet" if gamma is None else f"{gamma_name(gamma)}_*.parquet"
    files = sorted((Path(folder) / table).glob(pattern))
    frames = [read_table(f, table, key) for f in files]
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame(columns=list(SCHEMAS[table]))


def packing_of(row: Any, scene: Any):
    """The :class:`granjam.Packing` of one row of a packings table (a namedtuple from
    ``itertuples()`` or a mapping), in ``scene`` (a :class:`granjam.Scene` or a width)."""
    from ..packing import Packing
    from ..scene import as_scene

    get = row.get if isinstance(row, dict) else lambda k: getattr(row, k, None)
    positions = np.ascontiguousarray(np.asarray(get("positions"), dtype=np.float64).reshape(-1, 2))
    supports = np.ascontiguousarray(np.asarray(get("supports"), dtype=np.int64).reshape(-1, 2))
    radii = get("radii")
    if radii is None or (isinstance(radii, float) and np.isnan(radii)):
        return Packing._trusted(positions, supports, as_scene(scene))
    radii = np.ascontiguousarray(np.asarray(radii, dtype=np.float64))
    if radii.shape != (len(positions),):
        raise StudyFileError(f"a packing of {len(positions)} disks with {radii.shape[0]} radii")
    return Packing._trusted(positions, supports, as_scene(scene), radii)

"""Run only the tapping chains of a paper-scale study (1000 + 5000 taps per Γ, a packing
every 10), resumably, into a chains folder; the discharges are run afterwards by
``lab/table1_discharges.py`` under any discharge rules.

    python lab/paper_chains.py FOLDER [--gammas 0.173,...] [--threads 1]
    python lab/paper_chains.py FOLDER --summary     # what FOLDER holds; runs nothing

The chains depend only on the model's tap rules and on the seed, so one set of chains
serves every model that shares those rules (``lab/table1_discharges.py`` checks it).

A chains folder is a study folder without ``study.json`` and without discharges (the
study runner's ``packings/``, ``series/`` and ``checkpoints/``, plus ``chains.json``, the
chains' model), so :func:`granjam.load` does not read it: :func:`read_chains` and
:func:`packing_of` below do, for this script and the lab scripts that use its chains
(``aperture_position``, ``effective_aperture``, ``silo_trend``, ``table1_discharges``).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
import pandas as pd

import granjam
from granjam.study import SCALES, StudySpec

# The runner's chain unit: no public call runs chains without their discharges.
from granjam.study.units import run_chain

TABLES = ("packings", "series")


def chains_model(folder: Path) -> granjam.Model:
    """The model the chains of ``folder`` ran (``chains.json``; folders from before it was
    written ran ``granjam.Model()``, the natural reading)."""
    path = Path(folder) / "chains.json"
    return granjam.Model.from_dict(json.loads(path.read_text())["model"]) if path.exists() else granjam.Model()


def _file_meta(path: Path) -> dict:
    """The provenance the study runner writes into every Parquet file's schema."""
    import pyarrow.parquet as pq

    return json.loads((pq.read_schema(path).metadata or {}).get(b"granjam", b"{}"))


def read_chains(folder: Path, table: str = "packings", gamma: float | None = None) -> pd.DataFrame:
    """Every row of ``table`` (``"packings"`` or ``"series"``) of a chains folder, or of
    one Γ, sorted by Γ, replica and tap.

    Raises
    ------
    ValueError
        If ``table`` is unknown, or a file belongs to other chains than the folder's
        first file (another study key) or than ``chains.json`` (another model).
    FileNotFoundError
        If the folder holds no such file.
    """
    if table not in TABLES:
        raise ValueError(f"table must be one of {TABLES}, got {table!r}")
    folder = Path(folder)
    pattern = "*.parquet" if gamma is None else f"g{gamma:g}_r*.parquet"
    files = sorted((folder / table).glob(pattern))
    if not files:
        raise FileNotFoundError(f"{folder / table}: no {pattern} (not a chains folder of lab/paper_chains.py?)")
    model = chains_model(folder)
    key = None
    frames = []
    for f in files:
        meta = _file_meta(f)
        key = meta.get("study_key") if key is None else key
        if meta.get("study_key") != key:
            raise ValueError(f"{f}: written by other chains (key {meta.get('study_key')!r}, not {key!r})")
        if "model" not in meta or granjam.Model.from_dict(meta["model"]).key != model.key:
            raise ValueError(f"{f}: written under another model than {folder / 'chains.json'}'s")
        frames.append(pd.read_parquet(f))
    out = pd.concat(frames, ignore_index=True)
    return out.sort_values(["gamma", "replica", "tap"]).reset_index(drop=True)


def provenance(folder: Path) -> dict:
    """The provenance of the chains of ``folder``, as the study runner wrote it into its
    first packings file: ``spec`` (the protocol: ``n``, ``width``, taps, ``seed`` ...),
    ``model``, ``study_key``, ``granjam_version``, ``git_commit``."""
    files = sorted((Path(folder) / "packings").glob("*.parquet"))
    if not files:
        raise FileNotFoundError(
            f"{Path(folder) / 'packings'}: no packings (not a chains folder of lab/paper_chains.py?)"
        )
    return _file_meta(files[0])


def chains_width(folder: Path) -> float:
    """The box width of the chains of ``folder``."""
    return float(provenance(folder)["spec"]["width"])


def packing_of(row, width: float) -> granjam.Packing:
    """The :class:`granjam.Packing` of one row of :func:`read_chains`'s packings."""
    positions = np.asarray(row.positions, dtype=np.float64).reshape(-1, 2)
    supports = np.asarray(row.supports, dtype=np.int64).reshape(-1, 2)
    return granjam.Packing(positions, supports, width)


def summary(folder: Path) -> pd.DataFrame:
    """Per Γ: the last tap reached and the packings saved (none before the production taps)."""
    taps = read_chains(folder, "series").groupby("gamma")["tap"].max().rename("last_tap")
    try:
        saved = read_chains(folder, "packings").groupby("gamma").size().rename("packings")
    except FileNotFoundError:
        saved = pd.Series(dtype=int, name="packings")
    return pd.concat([taps, saved], axis=1).fillna({"packings": 0}).astype({"packings": int}).reset_index()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("folder", type=Path)
    ap.add_argument("--gammas", default=None, help="comma-separated; default: Table 1's")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--model", default="natural", help="a preset name")
    ap.add_argument("--summary", action="store_true", help="print what the folder holds; run nothing")
    args = ap.parse_args()
    if args.summary:
        try:
            table = summary(args.folder)
        except FileNotFoundError as e:
            raise SystemExit(f"{e}: no chain segment written yet") from None
        print(f"{args.folder}: chains of {chains_model(args.folder)!r}")
        print(table.to_string(index=False))
        return
    kwargs = dict(SCALES["paper"])
    if args.gammas:
        kwargs["gammas"] = tuple(float(g) for g in args.gammas.split(","))
    spec = StudySpec(model=granjam.Model.preset(args.model), scale="paper", **kwargs)
    # The chains' model, for lab/table1_discharges.py to check its tap rules against.
    args.folder.mkdir(parents=True, exist_ok=True)
    (args.folder / "chains.json").write_text(json.dumps({"model": spec.model.to_dict()}))
    for gamma in spec.gammas:
        t0 = time.perf_counter()
        n = run_chain(args.folder, spec, gamma, 0, threads=args.threads)
        print(f"gamma {gamma:g}: {n} segments in {time.perf_counter() - t0:.0f} s", flush=True)


if __name__ == "__main__":
    main()

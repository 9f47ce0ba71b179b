"""A study read back from its folder: :func:`load` and the :class:`Study` it returns."""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import pandas as pd

from ..packing import Packing
from .manifest import MANIFEST, read_records
from .spec import StudySpec
from .storage import SCHEMAS, StudyFileError, packing_of, read_tables
from .units import pending, read_recorded

__all__ = ["Study", "load"]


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
        legacy: bool = False,
    ):
        self.folder = folder
        self._legacy = legacy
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
        """Every unit of the study is done, its files intact (a study of granjam 0.1:
        every packing and discharge of the spec is there)."""
        if self._legacy:
            spec = self.spec
            per_gamma = spec.packings_per_gamma
            return len(self.packings) == len(spec.gammas) * per_gamma and len(self.discharges) == len(
                spec.gammas
            ) * per_gamma * len(spec.openings)
        return not pending(self.folder, self.spec)

    def packing(self, i: int) -> Packing:
        """The :class:`granjam.Packing` of row ``i`` of :attr:`packings`."""
        return packing_of(next(self._packings.iloc[[i]].itertuples()), self.spec.scene)

    def packings_of(self, gamma: float) -> list[Packing]:
        """The saved packings of one Γ, in index order."""
        rows = self._packings[self._packings["gamma"] == gamma]
        return [packing_of(r, self.spec.scene) for r in rows.itertuples()]

    def __repr__(self) -> str:
        return (
            f"Study({str(self.folder)!r}, gammas={list(self.spec.gammas)}, packings={len(self.packings)}, "
            f"discharges={len(self.discharges)}, complete={self.complete}, model={self.spec.model!r})"
        )


def load(folder: str | Path) -> Study:
    """Read a study folder written by :func:`run_study` (``granjam reproduce``).

    Only the files the study's manifest lists are read, each checked against its record
    (rows, size, SHA-256) and its Parquet page checksums. A listed file that is missing
    leaves the study incomplete (:attr:`Study.complete`; rerunning the study's command
    rebuilds it); a file the manifest does not list (a copy, a backup) is ignored, with a
    warning naming it. A folder written before manifests (granjam 0.1) is read file by
    file as it was then, with a warning.

    Raises
    ------
    FileNotFoundError
        If ``folder`` holds no study.
    StudyFileError
        (a ValueError) for a damaged file (truncated, bytes changed, other schema), a
        damaged manifest record, or a file written by another study; the message names
        the file.
    """
    folder = Path(folder)
    path = folder / "study.json"
    if not path.exists():
        raise FileNotFoundError(f"{folder}: no study here (no study.json)")
    if not path.is_file():
        raise StudyFileError(f"{path}: not a file")
    try:
        meta = json.loads(path.read_text())
        spec = StudySpec.from_dict(meta["spec"])
        if not isinstance(meta.get("sessions"), list):
            raise TypeError("its sessions are not a list")
    except (ValueError, KeyError, TypeError, RecursionError) as exc:
        raise StudyFileError(f"{path}: not a granjam study record ({type(exc).__name__}: {exc})") from None
    key = spec.key
    if not (folder / MANIFEST).is_dir():
        warnings.warn(
            f"{folder}: a study written before manifests (granjam 0.1): its files are read as they are, unchecked",
            UserWarning,
            stacklevel=2,
        )
        tables = {t: read_tables(folder, t, key) for t in SCHEMAS}
        return Study(folder, spec, meta, tables["packings"], tables["series"], tables["discharges"], legacy=True)
    records = read_records(folder, key)
    tables = {t: read_recorded(folder, spec, records, t)[0] for t in SCHEMAS}
    listed = {rel for r in records.values() for rel in r["files"]}
    stray = sorted(
        str(p.relative_to(folder))
        for sub in ("series", "packings", "discharges", "checkpoints")
        for p in (folder / sub).glob("*")
        if p.is_file() and not p.name.startswith(".") and str(p.relative_to(folder)) not in listed
    )
    if stray:
        warnings.warn(
            f"{folder}: ignored {len(stray)} file(s) the study's manifest does not list: {', '.join(stray[:5])}"
            + (" ..." if len(stray) > 5 else ""),
            UserWarning,
            stacklevel=2,
        )
    return Study(folder, spec, meta, tables["packings"], tables["series"], tables["discharges"])

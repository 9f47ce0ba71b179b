"""A study read back from its folder: :func:`load` and the :class:`Study` it returns."""

from __future__ import annotations

import json
import re
import warnings
from pathlib import Path
from typing import Any

import pandas as pd

from ..packing import Packing
from .manifest import MANIFEST, read_records
from .spec import StudySpec, item_label
from .storage import SCHEMAS, StudyFileError, packing_of, read_tables, rerun_command
from .units import pending, read_recorded

__all__ = ["Study", "load", "read_study_record", "written_before_manifests"]

_SEGMENT_CHECKPOINT = re.compile(r"_r\d+_t\d+\.npz$")
"""A checkpoint of one segment (``g<Γ>_r<R>_t<b>.npz``): written only since manifests;
granjam 0.1 kept one checkpoint per chain (``g<Γ>_r<R>.npz``)."""


def _is_0_1(version: Any) -> bool:
    return isinstance(version, str) and re.match(r"0\.1(?![0-9])", version) is not None


def read_study_record(folder: Path) -> dict[str, Any]:
    """The folder's ``study.json``, read and checked.

    Raises
    ------
    FileNotFoundError
        If there is none.
    StudyFileError
        If it is not a granjam study record; the message says how to recover.
    """
    path = folder / "study.json"
    if not path.exists():
        raise FileNotFoundError(f"{folder}: no study here (no study.json)")
    if not path.is_file():
        raise StudyFileError(f"{path}: not a file; move it away and rerun {rerun_command(folder)}")
    try:
        meta = json.loads(path.read_text())
        StudySpec.from_dict(meta["spec"])
        if not isinstance(meta.get("sessions"), list):
            raise TypeError("its sessions are not a list")
    except (OSError, ValueError, KeyError, TypeError, RecursionError) as exc:
        raise StudyFileError(
            f"{path}: not a granjam study record ({type(exc).__name__}: {' '.join(str(exc).split())}); restore it from "
            f"a backup, or remove it and rerun {rerun_command(folder)}: the manifest keeps every unit done (the "
            "record of the sessions before is lost)"
        ) from None
    return meta


def written_before_manifests(folder: Path, meta: dict[str, Any]) -> bool:
    """Whether a folder without ``manifest/`` is a study of granjam 0.1, which wrote none:
    every session its ``study.json`` records says granjam 0.1, and no checkpoint is of a
    segment (granjam 0.1 kept one per chain). A later study that lost its manifest is
    not one: it is refused, not read unchecked."""
    sessions = meta.get("sessions")
    if not sessions or not all(isinstance(s, dict) and _is_0_1(s.get("granjam_version")) for s in sessions):
        return False
    return not any(_SEGMENT_CHECKPOINT.search(p.name) for p in (folder / "checkpoints").glob("*.npz"))


def manifest_missing(folder: Path, meta: dict[str, Any]) -> StudyFileError:
    """The refusal of a study whose ``manifest/`` is lost, with the way back."""
    versions = sorted({str(s.get("granjam_version")) for s in meta["sessions"] if isinstance(s, dict)})
    by = f" (written by granjam {', '.join(versions)})" if versions else ""
    manifest = folder / MANIFEST
    what = "is not a folder" if manifest.exists() else "is missing"
    return StudyFileError(
        f"{manifest}: the manifest of this study{by} {what}: it lists the files of every unit done, and without it "
        f"no file can be checked; granjam verify {folder} --repair rebuilds the records its files prove (and names "
        f"the rest), then {rerun_command(folder)} runs every unit left"
    )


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
    avalanches : pandas.DataFrame
        With :attr:`flows`, one row per avalanche of every flow sequence, in order:
        ``gamma``, ``D``, ``item`` (the opening, ``"D@centre"``), ``packing`` (the index of
        the packing that started it), ``replica``, ``tap``, ``seed`` (the sequence's,
        :func:`granjam.study.flows.sequence_seed`), the columns of
        :attr:`granjam.Flow.avalanches` (``avalanche``, ``s``, ``sweeps``, ``time``,
        ``last_exit``, ``inside``, ``removed``, ``ended``, ``k``, ``span``, ``reach``,
        ``members``, ``opening``, ``moves``; ``s_by_opening`` for a group of openings),
        ``discharge_delta`` and ``unit`` (the unit of work that wrote it). Empty without
        flows.
    flows : FlowSpec or None
        The flows' settings (:attr:`StudySpec.flows`).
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
        avalanches: pd.DataFrame | None = None,
    ):
        self.folder = folder
        self._legacy = legacy
        self.spec = spec
        self.meta = meta
        self._packings = packings.sort_values(["gamma", "index"]).reset_index(drop=True)
        self.packings = self._packings.drop(columns=["positions", "supports"])
        self.series = series.sort_values(["gamma", "replica", "tap"]).reset_index(drop=True)
        self.discharges = discharges.sort_values(["gamma", "packing", "D"]).reset_index(drop=True)
        if avalanches is None or not len(avalanches):
            avalanches = pd.DataFrame(columns=list(SCHEMAS["avalanches"]))
        else:
            order = {label: j for j, label in enumerate(item_label(o) for o in spec.openings)}
            avalanches = avalanches.assign(_item=avalanches["item"].map(order))
            avalanches = avalanches.sort_values(["gamma", "_item", "packing", "avalanche"]).drop(columns="_item")
        self.avalanches = avalanches.reset_index(drop=True)

    @property
    def flows(self):
        """The flows' settings (:attr:`StudySpec.flows`; None without)."""
        return self.spec.flows

    def sequence(self, gamma: float, packing: int, item: int = 0):
        """The flow sequence of the study from packing ``packing`` (its index in the Γ's
        set) of ``gamma`` through opening ``item`` (its index in the spec's openings), run
        again: the :class:`granjam.Flow` whose avalanches are the study's rows of it, bit
        for bit, with what the table does not keep (every disk out, the final silo).

        Raises
        ------
        ValueError
            If the study has no flows, or no such sequence (naming what it has).
        """
        from ..flowing import flow
        from .flows import sequence_seed

        spec = self.spec
        if spec.flows is None:
            raise ValueError(f"{self.folder}: this study has no flows")
        if gamma not in spec.gammas:
            raise ValueError(f"gamma must be one of the study's {list(spec.gammas)}, got {gamma!r}")
        if (item, packing) not in spec.sequences():
            raise ValueError(
                f"no flow sequence from packing {packing!r} through item {item!r}: the study starts one from packings "
                f"{spec.flows.starts(spec.packings_per_gamma)} through items 0..{len(spec.openings) - 1}"
            )
        rows = self._packings[(self._packings["gamma"] == gamma) & (self._packings["index"] == packing)]
        if len(rows) != 1:
            raise ValueError(
                f"{self.folder}: packing {packing} of gamma {gamma:g} is not saved (the study is incomplete)"
            )
        opening = spec.openings[item]
        return flow(
            packing_of(next(rows.itertuples()), spec.scene),
            list(opening) if isinstance(opening, tuple) else opening,
            avalanches=spec.flows.avalanches, model=spec.model,
            seed=sequence_seed(spec.protocol.seed, gamma, packing, opening), **spec.flows.flow_arguments(),
        )  # fmt: skip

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
            f"discharges={len(self.discharges)}, "
            + (f"avalanches={len(self.avalanches)}, " if self.flows is not None else "")
            + f"complete={self.complete}, model={self.spec.model!r})"
        )


def load(folder: str | Path) -> Study:
    """Read a study folder written by :func:`run_study` (``granjam reproduce``).

    Only the files the study's manifest lists are read, each checked against its record
    (rows, size, SHA-256) and its Parquet page checksums. A listed file that is missing
    leaves the study incomplete (:attr:`Study.complete`; rerunning the study's command
    rebuilds it); a file the manifest does not list (a copy, a backup) is ignored, with a
    warning naming it. A folder written before manifests (granjam 0.1: every session
    its ``study.json`` records says so) is read file by file as it was then, with a
    warning; a later study whose ``manifest/`` is lost is refused, saying how to rebuild
    it (``granjam verify FOLDER --repair``, :func:`granjam.study.verify`).

    Raises
    ------
    FileNotFoundError
        If ``folder`` holds no study.
    StudyFileError
        (a ValueError) for a damaged file (truncated, bytes changed, other schema), a
        damaged or lost manifest, or a file written by another study; the message names
        the file and says what to do.
    """
    folder = Path(folder)
    meta = read_study_record(folder)
    spec = StudySpec.from_dict(meta["spec"])
    key = spec.key
    if not (folder / MANIFEST).is_dir():
        if not written_before_manifests(folder, meta):
            raise manifest_missing(folder, meta)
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
        for sub in ("series", "packings", "discharges", "checkpoints", "avalanches", "flows")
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
    return Study(
        folder, spec, meta, tables["packings"], tables["series"], tables["discharges"], avalanches=tables["avalanches"]
    )

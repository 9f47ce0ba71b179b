"""A study read back from its folder: :func:`load` and the :class:`Study` it returns."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd

from ..packing import Packing
from .spec import StudySpec
from .storage import StudyFileError, packing_of, read_tables
from .units import pending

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
        read_tables(folder, "packings", key), read_tables(folder, "series", key), read_tables(folder, "discharges", key),
    )  # fmt: skip

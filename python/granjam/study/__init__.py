"""Studies that survive and scale: a study is a model plus a protocol, cut into units of
work that are written atomically, resumed where they stopped, and run in this process
or on Dask workers (:mod:`granjam.study.runner`); stored as Parquet with provenance
(:mod:`granjam.study.storage`)."""

from .runner import Study, load, run_study
from .spec import PAPER_GAMMAS, SCALES, StudySpec
from .storage import StudyFileError

__all__ = ["PAPER_GAMMAS", "SCALES", "Study", "StudyFileError", "StudySpec", "load", "run_study"]

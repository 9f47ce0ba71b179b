"""Studies that survive and scale: a study is a model, a scene and a protocol at each Γ,
with its openings (:mod:`granjam.study.spec`), cut into units of work that are written
atomically and resumed where they stopped (:mod:`granjam.study.units`), run in this
process or on Dask workers (:mod:`granjam.study.executors`), stored as Parquet with
provenance (:mod:`granjam.study.storage`) and read back (:mod:`granjam.study.results`);
:func:`verify` checks a folder and rebuilds a lost manifest (:mod:`granjam.study.verification`)."""

from .flows import FlowSpec, sequence_seed
from .results import Study, load
from .runner import run_study
from .spec import PAPER_GAMMAS, SCALE_MODELS, SCALES, StudySpec
from .storage import StudyFileError, packing_of, read_tables
from .verification import FolderCheck, verify

__all__ = [
    "FlowSpec",
    "FolderCheck",
    "PAPER_GAMMAS",
    "SCALES",
    "SCALE_MODELS",
    "Study",
    "StudyFileError",
    "StudySpec",
    "load",
    "packing_of",
    "read_tables",
    "run_study",
    "sequence_seed",
    "verify",
]

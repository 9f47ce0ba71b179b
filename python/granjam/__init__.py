"""granjam: tapped 2D granular packings and their jamming through an opening.

A Rust core runs the Manna–Khakhar pseudo-dynamics of massless, perfectly inelastic,
non-slipping hard disks (diameter 1, or disks of several sizes) in a box with a flat
base and two walls, with fixed circular obstacles, inclined walls (a hopper) and several
openings in the base where a :class:`Scene` has them; this package is its Python front end. ``granjam.reference`` is a pure-Python kernel that
replays the same rules and random stream, written for clarity, used to test the core.
"""

from importlib.metadata import PackageNotFoundError as _PackageNotFoundError
from importlib.metadata import version as _version

try:
    __version__ = _version("granjam")
except _PackageNotFoundError:  # pragma: no cover - running from a source tree without metadata
    __version__ = "0+unknown"

from . import animation, io, paper, plots, reference, reproduce, study
from ._core import DepositionStuckError
from .accuracy import ACCURACY_LEVELS, delta_for
from .arch_analysis import ArchStatistics, arch_statistics, arches, p_arch
from .deposition import deposit, random_initial
from .discharging import (
    DISCHARGE_STREAMS,
    PAPER_APERTURES,
    FirstLayerOpening,
    discharge,
    discharge_repeated,
    discharge_stream,
    discharges,
    first_layer_opening,
)
from .flowing import Flow, flow
from .jamming import jamming, mean_avalanche
from .measures import bulk_window, packing_fraction
from .model import PRESETS, Model
from .packing import BASE, FIRST_OBSTACLE, FIRST_WALL, LEFT_WALL, NONE, RIGHT_WALL, Packing, obstacle_code, wall_code
from .protocol import Protocol
from .records import Discharge
from .scene import MAX_POLYGON_VERTICES, Obstacle, Opening, Polygon, Scene, Wall
from .sizes import Bidisperse
from .stats import block_means, block_sem
from .study import FlowSpec, Study, StudyFileError, StudySpec, load, run_study
from .tapping import Ensemble, steady_state, tap
from .threads import get_num_threads, set_num_threads

__all__ = [
    "__version__",
    "Study",
    "StudyFileError",
    "StudySpec",
    "animation",
    "io",
    "load",
    "run_study",
    "study",
    "Model",
    "Opening",
    "Obstacle",
    "obstacle_code",
    "wall_code",
    "PRESETS",
    "Protocol",
    "Scene",
    "Wall",
    "Polygon",
    "MAX_POLYGON_VERTICES",
    "Bidisperse",
    "paper",
    "ACCURACY_LEVELS",
    "delta_for",
    "block_means",
    "block_sem",
    "DISCHARGE_STREAMS",
    "Discharge",
    "FirstLayerOpening",
    "PAPER_APERTURES",
    "discharge",
    "discharge_repeated",
    "discharge_stream",
    "discharges",
    "first_layer_opening",
    "Flow",
    "FlowSpec",
    "flow",
    "jamming",
    "mean_avalanche",
    "ArchStatistics",
    "Ensemble",
    "arch_statistics",
    "arches",
    "get_num_threads",
    "p_arch",
    "set_num_threads",
    "steady_state",
    "tap",
    "BASE",
    "DepositionStuckError",
    "LEFT_WALL",
    "NONE",
    "Packing",
    "bulk_window",
    "packing_fraction",
    "RIGHT_WALL",
    "FIRST_OBSTACLE",
    "FIRST_WALL",
    "deposit",
    "plots",
    "reference",
    "reproduce",
    "random_initial",
]

"""Type stubs of the Rust extension ``granjam._core`` (hand-written; keep in sync with rust/python/)."""

from collections.abc import Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

NONE: int
BASE: int
LEFT_WALL: int
RIGHT_WALL: int
FIRST_OBSTACLE: int
FIRST_WALL: int
MAX_OBSTACLE_RADIUS: float
MAX_WALLS: int
MAX_OBSTACLES: int
MAX_POLYGON_VERTICES: int
CONTACT_TOL: float
ZERO_MOVE: float

class DepositionStuckError(RuntimeError): ...

MAX_MC_LOOPS: int
MODEL_CHOICES: dict[str, tuple[str, ...]]

_ModelDict = dict[str, Any]
"""A model as ``granjam.Model.to_dict()`` makes it: the one way a model crosses the boundary."""
_SceneDict = dict[str, Any]
"""A scene as ``granjam.Scene.to_dict()`` makes it: ``{"width": W, "openings": [{"width": D, "center": c}]}``."""
_OpeningDict = dict[str, float]
"""An opening as ``granjam.Opening.to_dict()`` makes it (placed: its centre set)."""
_ProtocolDict = dict[str, Any]
"""A protocol as ``granjam.Protocol.to_dict()`` makes it."""

def build_info() -> dict[str, Any]:
    """``{"git_commit": str | None, "git_dirty": bool | None, "version": str}``, stamped at build time (build.rs)."""

def default_model() -> _ModelDict: ...
def check_model(model: _ModelDict) -> _ModelDict: ...
def default_protocol() -> _ProtocolDict: ...
def check_protocol(protocol: _ProtocolDict) -> None: ...
def check_scene(scene: _SceneDict) -> None: ...
def random_initial(
    n: int, scene: _SceneDict, seed: int, packing: float, radii: npt.NDArray[np.float64] | None = None
) -> npt.NDArray[np.float64]: ...
def deposit(
    positions: npt.NDArray[np.float64],
    scene: _SceneDict,
    model: _ModelDict,
    seed: int,
    max_moves_per_disk: int | None = None,
    radii: npt.NDArray[np.float64] | None = None,
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.int64], dict[str, Any]]: ...
def check_packing(
    positions: npt.NDArray[np.float64],
    supports: npt.NDArray[np.int64],
    scene: _SceneDict,
    deposited: bool,
    radii: npt.NDArray[np.float64] | None = None,
) -> None: ...
def packing_fraction(
    positions: npt.NDArray[np.float64],
    scene: _SceneDict,
    x0: float,
    x1: float,
    y0: float,
    y1: float,
    radii: npt.NDArray[np.float64] | None = None,
) -> float: ...
def tap(
    positions: npt.NDArray[np.float64],
    scene: _SceneDict,
    amplitude: float,
    model: _ModelDict,
    seed: int,
    radii: npt.NDArray[np.float64] | None = None,
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.int64], dict[str, Any]]: ...
def chain_segments(
    model: _ModelDict,
    scene: _SceneDict,
    protocol: _ProtocolDict,
    amplitude: float,
    starts: list[tuple[int, tuple[int, npt.NDArray[np.float64], npt.NDArray[np.int64], int] | None]],
    until: int,
    threads: int,
    radii: npt.NDArray[np.float64] | None = None,
) -> tuple[
    npt.NDArray[np.float64],
    npt.NDArray[np.int64],
    npt.NDArray[np.int64],
    npt.NDArray[np.float64],
    list[tuple[int, npt.NDArray[np.float64], npt.NDArray[np.int64], int]],
]: ...
def find_arches(
    positions: npt.NDArray[np.float64],
    supports: npt.NDArray[np.int64],
    scene: _SceneDict,
    radii: npt.NDArray[np.float64] | None = None,
) -> tuple[npt.NDArray[np.int64], npt.NDArray[np.int64], npt.NDArray[np.float64]]: ...
def bulk_window(
    positions: npt.NDArray[np.float64], scene: _SceneDict, margin: float
) -> tuple[float, float, float, float] | None: ...

_DischargeArrays = tuple[
    npt.NDArray[np.int64],
    npt.NDArray[np.int64],
    npt.NDArray[np.float64],
    npt.NDArray[np.int64],
    bool,
    npt.NDArray[np.int64],
    float,
    dict[str, Any],
    tuple[
        npt.NDArray[np.int64],
        npt.NDArray[np.float64],
        npt.NDArray[np.int64],
        npt.NDArray[np.int64],
        npt.NDArray[np.float64],
    ],
]

def discharge(
    positions: npt.NDArray[np.float64],
    supports: npt.NDArray[np.int64],
    scene: _SceneDict,
    model: _ModelDict,
    stream: int,
    remove: list[int] = ...,
    radii: npt.NDArray[np.float64] | None = None,
    recirculate: int | None = None,
    stop_after: int | None = None,
) -> _DischargeArrays: ...
def discharge_stream(seed: int, packing: int, groups: list[list[_OpeningDict]], item: int, scheme: str) -> int: ...
def discharge_batch(
    positions: npt.NDArray[np.float64],
    supports: npt.NDArray[np.int64],
    scene: _SceneDict,
    groups: list[list[_OpeningDict]],
    model: _ModelDict,
    streams: tuple[int, int, str],
    threads: int,
    radii: npt.NDArray[np.float64] | None = None,
) -> tuple[
    npt.NDArray[np.int64],
    npt.NDArray[np.int64],
    npt.NDArray[np.int64],
    npt.NDArray[np.float64],
    npt.NDArray[np.int64],
    npt.NDArray[np.int64],
    npt.NDArray[np.int64],
]: ...
def discharge_frames(
    positions: npt.NDArray[np.float64],
    supports: npt.NDArray[np.int64],
    scene: _SceneDict,
    model: _ModelDict,
    stream: int,
    every: int,
    radii: npt.NDArray[np.float64] | None = None,
    remove: Sequence[int] = ...,
    recirculate: int | None = None,
    stop_after: int | None = None,
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.int64], _DischargeArrays]: ...
def settle(
    positions: npt.NDArray[np.float64],
    supports: npt.NDArray[np.int64],
    scene: _SceneDict,
    model: _ModelDict,
    stream: int,
    radii: npt.NDArray[np.float64] | None = None,
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.int64], dict[str, Any]]: ...

"""Type stubs of the Rust extension ``granjam._core`` (hand-written; keep in sync with rust/python/)."""

from typing import Any

import numpy as np
import numpy.typing as npt

NONE: int
BASE: int
LEFT_WALL: int
RIGHT_WALL: int
CONTACT_TOL: float
ZERO_MOVE: float

class DepositionStuckError(RuntimeError): ...

def random_initial(n: int, width: float, seed: int, packing: float) -> npt.NDArray[np.float64]: ...
def deposit(
    positions: npt.NDArray[np.float64],
    width: float,
    delta: float,
    seed: int,
    max_moves_per_disk: int | None = None,
    move_order: str = "sweeps",
    support_loss: str = "keep", kernel: str = "plain",
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.int64], dict[str, Any]]: ...
def check_packing(
    positions: npt.NDArray[np.float64],
    supports: npt.NDArray[np.int64],
    width: float,
    deposited: bool,
) -> None: ...
def packing_fraction(positions: npt.NDArray[np.float64], x0: float, x1: float, y0: float, y1: float) -> float: ...
def tap(
    positions: npt.NDArray[np.float64], width: float, amplitude: float, mc_loops: int, delta: float, scale_from: float, seed: int,
    move_order: str = "sweeps", support_loss: str = "keep", kernel: str = "plain",
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.int64], dict[str, Any]]: ...
def steady_state(
    n: int, width: float, amplitude: float, mc_loops: int, delta: float, scale_from: float,
    equilibration_taps: int, production_taps: int, save_every: int, initial_packing: float,
    margin: float, replicas: int, seed: int, threads: int, move_order: str = "sweeps", support_loss: str = "keep", kernel: str = "plain",
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.int64], npt.NDArray[np.int64], npt.NDArray[np.float64]]: ...
def find_arches(
    positions: npt.NDArray[np.float64], supports: npt.NDArray[np.int64], width: float
) -> tuple[npt.NDArray[np.int64], npt.NDArray[np.int64], npt.NDArray[np.float64]]: ...
def bulk_window(positions: npt.NDArray[np.float64], width: float, margin: float) -> tuple[float, float, float, float] | None: ...
def discharge(
    positions: npt.NDArray[np.float64], supports: npt.NDArray[np.int64], width: float, aperture: float, center: float,
    delta: float, seed: int, move_order: str = "sweeps", support_loss: str = "keep", kernel: str = "plain", remove: list[int] = ...,
) -> tuple[
    npt.NDArray[np.int64], npt.NDArray[np.int64], npt.NDArray[np.float64], npt.NDArray[np.int64],
    bool, npt.NDArray[np.int64], float, dict[str, Any],
]: ...
def discharge_batch(
    positions: npt.NDArray[np.float64], supports: npt.NDArray[np.int64], width: float, apertures: list[float],
    center: float, delta: float, seed: int, threads: int, move_order: str = "sweeps", support_loss: str = "keep", kernel: str = "plain",
) -> tuple[
    npt.NDArray[np.int64], npt.NDArray[np.int64], npt.NDArray[np.int64], npt.NDArray[np.float64], npt.NDArray[np.int64]
]: ...

"""Argument checks shared by the kernels (the model checks its own fields): TypeError for wrong types, ValueError for bad values."""

from __future__ import annotations

import numbers
import operator

import numpy as np

__all__ = ["amplitude_of", "as_positions", "as_seed", "as_width", "as_count", "as_real", "gamma_of"]


def as_real(value: object, name: str) -> float:
    """A finite real number (bool is not one)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a real number, got {type(value).__name__}")
    try:
        value = float(value)
    except OverflowError:  # an int beyond float64
        raise ValueError(f"{name} must be finite, got an integer of {int(value).bit_length()} bits") from None
    if not np.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value}")
    return value


def as_count(value: object, name: str, minimum: int = 0) -> int:
    """An integer >= minimum (bool is not one)."""
    if isinstance(value, bool):
        raise TypeError(f"{name} must be an integer, got bool")
    try:
        value = operator.index(value)
    except TypeError:
        raise TypeError(f"{name} must be an integer, got {type(value).__name__}") from None
    if value < minimum:
        raise ValueError(f"{name} must be >= {minimum}, got {value}")
    return value


def as_seed(seed: object) -> int:
    """A seed: an integer in [0, 2**64)."""
    seed = as_count(seed, "seed")
    if seed >= 2**64:
        raise ValueError(f"seed must be < 2**64, got {seed}")
    return seed


def as_width(width: object) -> float:
    """Check a box width: a real number >= 1 (one diameter)."""
    width = as_real(width, "width")
    if width < 1.0:
        raise ValueError(f"width must be a finite number >= 1 (one disk diameter), got {width}")
    return width


def as_positions(positions: object, name: str = "positions") -> np.ndarray:
    """Check and convert disk centres to a C-contiguous (N, 2) float64 array (a copy)."""
    arr = np.asarray(positions)
    if arr.dtype == object or not (np.issubdtype(arr.dtype, np.floating) or np.issubdtype(arr.dtype, np.integer)):
        raise TypeError(f"{name} must be an array of real numbers, got dtype {arr.dtype}")
    if arr.ndim != 2 or arr.shape[1] != 2:
        if not (arr.ndim == 1 and arr.size == 0):
            raise ValueError(f"{name} must have shape (N, 2), got {arr.shape}")
        arr = arr.reshape(0, 2)
    arr = np.array(arr, dtype=np.float64, order="C", copy=True)
    if not np.all(np.isfinite(arr)):
        bad = int(np.flatnonzero(~np.all(np.isfinite(arr), axis=1))[0])
        raise ValueError(f"{name}[{bad}] is not finite: {arr[bad].tolist()}")
    return arr


def amplitude_of(gamma: object, amplitude: object) -> float:
    """The expansion factor ``A`` from ``gamma = sqrt(A - 1)`` or ``A`` itself (one of them)."""
    if (gamma is None) == (amplitude is None):
        raise ValueError("give exactly one of gamma and amplitude")
    if amplitude is not None:
        a = as_real(amplitude, "amplitude")
        if a <= 1.0:
            raise ValueError(f"amplitude A must be > 1, got {a}")
        return a
    g = as_real(gamma, "gamma")
    if g <= 0.0:
        raise ValueError(f"gamma must be > 0, got {g}")
    a = 1.0 + g * g
    if not np.isfinite(a):
        raise ValueError(f"gamma = {g:g} is too large: A = 1 + gamma**2 overflows float64")
    return a


def gamma_of(gamma: object, amplitude: object) -> float:
    """Γ of a call given ``gamma`` or ``amplitude`` (one of them)."""
    a = amplitude_of(gamma, amplitude)
    return as_real(gamma, "gamma") if gamma is not None else float(np.sqrt(a - 1.0))

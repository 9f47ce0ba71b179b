"""What the reference kernel and the Rust core must agree on, shared by the
test_reference_*.py files: the same packing, the same arches, the same discharge.

Both kernels get the same arguments and seeds and must reach the same result:
positions within 1e-9 (in practice bit for bit), identical supports, arches, exit
orders and move counts. Every reference result is also checked against the
invariants of a deposit (``Packing.check_deposited``)."""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import pytest

reference = pytest.importorskip(
    "granjam.reference", reason="granjam.reference needs granjam.packing, which needs the built granjam._core"
)
import granjam  # noqa: E402
from granjam import Model  # noqa: E402
from granjam.packing import Packing  # noqa: E402

RULES = [(order, loss) for order in ("sweeps", "random") for loss in ("keep", "fall")]


def assert_same_packing(rust: Packing, ref: Packing) -> None:
    ref.check_deposited()
    assert rust.width == ref.width
    assert rust.positions.shape == ref.positions.shape
    assert np.allclose(rust.positions, ref.positions, atol=1e-9, rtol=0), np.abs(rust.positions - ref.positions).max()
    assert np.array_equal(rust.supports, ref.supports), np.flatnonzero((rust.supports != ref.supports).any(axis=1))


def assert_same_arches(rust: Packing, ref: Packing) -> None:
    a, b = granjam.arches(rust), reference.arches(ref)
    assert list(a.columns) == list(b.columns) == ["k", "span", "members", "left", "right", "reach"]
    assert len(a) == len(b)
    for col in ("k", "left", "right"):
        assert a[col].dtype == b[col].dtype, col
        assert a[col].tolist() == b[col].tolist(), col
    assert np.allclose(a["span"].to_numpy(), b["span"].to_numpy(), atol=1e-9, rtol=0)
    assert np.allclose(a["reach"].to_numpy(), b["reach"].to_numpy(), atol=1e-9, rtol=0)
    assert [m.tolist() for m in a["members"]] == [m.tolist() for m in b["members"]]
    assert all(m.dtype == np.int64 for m in b["members"])


def assert_same_discharge(rust, ref) -> None:
    assert_same_packing(rust.packing, ref.packing)
    assert ref.avalanche_size == rust.avalanche_size == len(ref.exited)
    assert ref.exited.tolist() == rust.exited.tolist()  # same disks, same order
    assert ref.kept.tolist() == rust.kept.tolist()
    assert ref.jammed == rust.jammed
    assert ref.blocking_arch.tolist() == rust.blocking_arch.tolist()
    assert abs(ref.blocking_span - rust.blocking_span) <= 1e-9
    assert ref.moves == rust.moves
    assert ref.openings == rust.openings
    if len(ref.openings) == 1:
        assert (ref.aperture, ref.center) == (rust.aperture, rust.center)
    assert ref.exit_openings.tolist() == rust.exit_openings.tolist()
    assert np.allclose(ref.exit_positions, rust.exit_positions, atol=1e-9, rtol=0)
    assert [a.tolist() for a in ref.blocking_arches] == [a.tolist() for a in rust.blocking_arches]
    assert np.allclose(ref.blocking_spans, rust.blocking_spans, atol=1e-9, rtol=0)


@lru_cache(maxsize=None)
def deposited(n: int, width: float, delta: float, seed: int) -> Packing:
    """A Rust deposit (checked against the reference), the common input of the
    discharges so that both kernels start from the very same packing."""
    positions = granjam.random_initial(n, width, seed=seed, packing=0.35)
    rust = granjam.deposit(positions, width, seed=seed, model=Model(delta=delta, kernel="plain"))
    assert_same_packing(rust, reference.deposit(positions, width, seed=seed, model=Model(delta=delta, kernel="plain")))
    return rust

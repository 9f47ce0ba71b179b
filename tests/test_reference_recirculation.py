"""The pure-Python reference kernel against the Rust plain kernel under continuous
recirculation (issue 32; ``rust/kernel/recirculation.rs``): every disk out comes back at
once above the free surface, and the openings close after ``stop_after`` disks out.

Both kernels get the same packing, stream and recirculation seed, and must reach the
same flow bit for bit: positions (``==`` on the float64 arrays, not to a tolerance),
supports, the disks out in order, where and at which sweep each left, the counts, the
blocking arch, and whether the openings closed. The cases are the box (an opening that
jams and a wide one stopped by ``stop_after``), a hopper, an obstacle over the opening,
a polygon, a 1.4 mixture, disks removed first, two openings and the random move order;
more seeds are run under ``-m validation``."""

from __future__ import annotations

import numpy as np
import pytest

reference = pytest.importorskip(
    "granjam.reference", reason="granjam.reference needs granjam.packing, which needs the built granjam._core"
)
from reference_agreement import assert_same_discharge  # noqa: E402

import granjam  # noqa: E402
from granjam import Bidisperse, Model, Opening, Polygon, Scene, _core  # noqa: E402
from granjam.discharging import discharge_record  # noqa: E402
from granjam.packing import Packing  # noqa: E402

PLAIN = Model(delta=0.05, kernel="plain")
TRIANGLE = Polygon([(5.5, 5.0), (6.5, 5.0), (6.0, 5.8)])
# A spike whose tip stands above the packing: the returns' entry is set by it.
SPIKE = Polygon([(5.5, 5.0), (6.5, 5.0), (6.0, 9.0)])


def silo(n: int, scene: Scene | float, seed: int, model: Model = PLAIN, sizes: object = None) -> Packing:
    """A plain-kernel deposit of ``n`` disks in ``scene`` (closed), the common input."""
    extra = {} if sizes is None else {"sizes": sizes}
    closed = scene.closed() if isinstance(scene, Scene) else scene
    positions = granjam.random_initial(n, closed, seed=seed, packing=0.35, **extra)
    return granjam.deposit(positions, closed, seed=seed, model=model)


def core_flow(packing: Packing, opening: Opening, model: Model, stream: int, recirculate, stop_after, remove=()):
    """The plain kernel's recirculating discharge (``_core.discharge`` with
    ``recirculate=``) as a :class:`granjam.Discharge` and the core's info dict;
    ``opening`` may be a tuple of openings, open at once."""
    placed = opening if isinstance(opening, tuple) else (opening,)
    arrays = _core.discharge(
        packing.positions,
        packing.supports,
        packing.scene.with_openings(placed).to_dict(),
        model.to_dict(),
        stream,
        sorted(set(remove)),
        packing._core_radii,
        recirculate,
        stop_after,
    )
    return discharge_record(packing, placed, arrays), arrays[7]


def reference_flow(packing: Packing, opening: Opening, model: Model, stream: int, recirculate, stop_after, remove=()):
    return reference.discharge(
        packing,
        openings=opening if isinstance(opening, tuple) else (opening,),
        model=model,
        stream=stream,
        remove=list(remove),
        recirculate=recirculate,
        stop_after=stop_after,
        info=True,
    )


def assert_same_flow(packing: Packing, opening: Opening, model: Model, stream: int, recirculate, stop_after, remove=()):
    """Both kernels' recirculating flows agree bit for bit, and the flow is what a
    recirculation must be (every disk still in under its index, at rest, jammed or
    stopped). Returns the reference's discharge and info."""
    rust, rust_info = core_flow(packing, opening, model, stream, recirculate, stop_after, remove)
    ref, ref_info = reference_flow(packing, opening, model, stream, recirculate, stop_after, remove)
    assert_same_discharge(rust, ref)
    # Bit for bit, not to round-off.
    assert np.array_equal(rust.packing.positions, ref.packing.positions)
    assert np.array_equal(rust.exit_positions, ref.exit_positions)
    assert ref_info["exit_sweeps"].tolist() == np.asarray(rust_info["exit_sweeps"]).tolist()
    for key in ("elapsed_sweeps", "stopped", "moves", "falls", "rolls", "zero_moves", "sweeps", "max_moves_of_a_disk"):
        assert ref_info[key] == rust_info[key], key
    # What every recirculating flow is.
    n = len(packing)
    assert len(ref.packing) == n and ref.kept.tolist() == list(range(n))
    assert np.array_equal(ref.packing.radii, packing.radii)
    if ref_info["stopped"]:
        assert stop_after is not None and ref.avalanche_size == stop_after
        assert not ref.jammed and ref.blocking_arch.size == 0
    else:
        assert ref.jammed and ref.blocking_arch.size > 0
        assert stop_after is None or ref.avalanche_size < stop_after
    return ref, ref_info


def left_twice(d) -> bool:
    """Some disk left more than once: the flow recirculated for real."""
    return len(set(d.exited.tolist())) < d.avalanche_size


# ---------------------------------------------------------------------------
# The box
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("seed", [0, 1])
def test_the_box_jammed_and_stopped(seed):
    packing = silo(60, 8.0, seed)
    jam, _ = assert_same_flow(packing, Opening(2.0, 4.0), PLAIN, 11 + seed, 5 + seed, None)
    assert jam.jammed
    wide, info = assert_same_flow(packing, Opening(4.5, 4.0), PLAIN, 21 + seed, 7 + seed, 70)
    # More disks out than the silo holds: the silo was refilled as it flowed.
    assert info["stopped"] and left_twice(wide)


def test_a_jam_after_disks_came_back():
    # At D = 3.25 in this silo the flow jams after some disks left twice: the returns'
    # fall and the jam among them agree too.
    packing = silo(60, 8.0, 2)
    d, info = assert_same_flow(packing, Opening(3.25, 4.0), PLAIN, 3, 1, None)
    assert d.jammed and not info["stopped"] and left_twice(d)


def test_the_random_move_order_and_support_loss_fall():
    packing = silo(60, 8.0, 3)
    model = PLAIN.replace(move_order="random", support_loss="fall")
    d, info = assert_same_flow(packing, Opening(4.0, 4.0), model, 4, 2, 60)
    assert info["exit_sweeps"].tolist() == [0] * d.avalanche_size


# ---------------------------------------------------------------------------
# Fixed bodies, sizes, disks removed first
# ---------------------------------------------------------------------------


def top_of_disks(packing: Packing) -> float:
    return float((packing.positions[:, 1] + packing.radii).max())


def test_a_hopper():
    # Its walls reach 5.63, below the packing's top: the disks set the entry.
    scene = Scene.hopper(60, opening=3.5, width=10.0)
    packing = silo(60, scene, 4)
    d, info = assert_same_flow(packing, scene.openings[0], PLAIN, 5, 3, 60)
    assert info["stopped"] and left_twice(d)


def test_an_obstacle_over_the_opening():
    scene = Scene(10.0, obstacles=[(5.0, 4.0, 0.5)])
    packing = silo(60, scene, 5)
    d, info = assert_same_flow(packing, Opening(4.5, 5.0), PLAIN, 6, 4, 60)
    assert info["stopped"] and left_twice(d)


@pytest.mark.parametrize("polygon", [TRIANGLE, SPIKE], ids=["triangle", "spike"])
def test_a_polygon(polygon):
    scene = Scene(12.0, obstacles=[polygon])
    packing = silo(60, scene, 6)
    tip = max(y for _, y in polygon.vertices)
    assert (tip > top_of_disks(packing)) == (polygon is SPIKE)
    d, info = assert_same_flow(packing, Opening(4.5, 6.0), PLAIN, 7, 5, 60)
    assert info["stopped"] and left_twice(d)


def test_a_mixture_of_two_sizes():
    packing = silo(60, 10.0, 7, sizes=Bidisperse(ratio=1.4, fraction=0.5))
    assert len(np.unique(packing.radii)) == 2
    d, _ = assert_same_flow(packing, Opening(4.0, 5.0), PLAIN, 8, 6, 60)
    assert d.avalanche_size > 0


def test_disks_removed_first_come_back_uncounted():
    packing = silo(60, 8.0, 8)
    # The five lowest disks, taken out first: they come back above the surface at once,
    # before the flow starts, and are not counted towards the stop.
    lowest = np.argsort(packing.positions[:, 1], kind="stable")[:5].tolist()
    d, info = assert_same_flow(packing, Opening(4.5, 4.0), PLAIN, 9, 1, 40, remove=lowest)
    assert info["stopped"] and d.avalanche_size == 40
    assert all(d.packing.positions[i, 1] > packing.positions[i, 1] for i in lowest if i not in d.exited)
    # More disks removed than the stop allows out: the openings close only after the
    # flow's own three.
    d, info = assert_same_flow(packing, Opening(4.5, 4.0), PLAIN, 9, 1, 3, remove=lowest)
    assert info["stopped"] and d.avalanche_size == 3


def test_breaking_the_blocking_arch_and_flowing_on():
    packing = silo(60, 8.0, 8)
    jam, _ = assert_same_flow(packing, Opening(2.0, 4.0), PLAIN, 9, 1, None)
    assert jam.jammed
    arch = jam.blocking_arch.tolist()
    d, _ = assert_same_flow(jam.packing, Opening(2.0, 4.0), PLAIN, 10, 2, 30, remove=arch)
    # The arch's disks are still in, elsewhere.
    assert any(not np.array_equal(d.packing.positions[i], jam.packing.positions[i]) for i in arch)


@pytest.mark.parametrize("aperture", [3.5, 4.0])
def test_two_openings(aperture):
    # At D = 3.5 both openings jam after 43 disks out; at D = 4 the flow is stopped.
    packing = silo(60, 10.0, 0)
    openings = (Opening(aperture, 2.5), Opening(aperture, 7.5))
    d, info = assert_same_flow(packing, openings, PLAIN, 4, 2, 60)
    assert sorted(set(d.exit_openings.tolist())) == [0, 1]
    assert info["stopped"] == (aperture == 4.0)


# ---------------------------------------------------------------------------
# Refusals
# ---------------------------------------------------------------------------


def test_the_reference_refuses_what_the_core_refuses():
    packing = silo(30, 8.0, 1)
    opening = Opening(2.0, 4.0)
    bad = [
        (PLAIN, None, 5),  # stop_after without a recirculation
        (PLAIN, 1, 0),  # stop_after 0
        (PLAIN.replace(exit_rule="fall_through"), 1, None),  # the disks out pass below the base
    ]
    for model, recirculate, stop_after in bad:
        with pytest.raises(ValueError) as rust_error:
            core_flow(packing, opening, model, 1, recirculate, stop_after)
        with pytest.raises(ValueError) as ref_error:
            reference_flow(packing, opening, model, 1, recirculate, stop_after)
        assert str(ref_error.value) == str(rust_error.value)
    for kwargs in ({"recirculate": 1.5}, {"recirculate": 1, "stop_after": "3"}, {"info": 1}):
        with pytest.raises(TypeError):
            reference.discharge(packing, opening=opening, model=PLAIN, **kwargs)
    with pytest.raises(ValueError, match="recirculate"):
        reference.discharge(packing, opening=opening, model=PLAIN, recirculate=-1)


# ---------------------------------------------------------------------------
# More seeds
# ---------------------------------------------------------------------------


@pytest.mark.validation
@pytest.mark.parametrize("seed", range(10))
def test_many_seeds_in_every_scene(seed):
    stop = 120
    box = silo(100, 8.0, 100 + seed)
    for aperture in (2.0, 2.5, 3.0):
        assert_same_flow(box, Opening(aperture, 4.0), PLAIN, seed, 1000 + seed, None)
    assert_same_flow(box, Opening(4.5, 4.0), PLAIN, seed, 2000 + seed, stop)
    model = PLAIN.replace(move_order="random", support_loss="fall")
    assert_same_flow(box, Opening(4.0, 4.0), model, seed, 3000 + seed, stop)
    for scene, opening in (
        (Scene.hopper(60, opening=3.5, width=10.0), Opening(3.5, 5.0)),
        (Scene(10.0, obstacles=[(5.0, 3.0, 0.5)]), Opening(3.0, 5.0)),
        (Scene(12.0, obstacles=[TRIANGLE]), Opening(3.0, 6.0)),
    ):
        assert_same_flow(silo(80, scene, 200 + seed), opening, PLAIN, seed, 4000 + seed, stop)
    mixture = silo(80, 10.0, 300 + seed, sizes=Bidisperse(ratio=1.4, fraction=0.5))
    assert_same_flow(mixture, Opening(4.0, 5.0), PLAIN, seed, 5000 + seed, stop)
    jam, _ = assert_same_flow(box, Opening(2.0, 4.0), PLAIN, 50 + seed, 6000 + seed, None)
    assert_same_flow(jam.packing, Opening(2.0, 4.0), PLAIN, 60 + seed, 7000 + seed, 40, remove=jam.blocking_arch)

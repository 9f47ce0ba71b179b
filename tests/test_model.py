"""granjam.Model: validation of every field, round trips through dict, TOML and JSON,
the stable key, the repr, presets; and the new rule variants, bit for bit against the
reference kernel."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import granjam
from granjam import Model, reference

# field -> (good values, bad values with the exception they raise)
FIELDS = {
    "delta": (
        [0.0062, 1, 5.0, 1e-5, "draft", "fine"],
        [
            (0.0, ValueError),
            (-1.0, ValueError),
            (math.nan, ValueError),
            (math.inf, ValueError),
            ("quick", ValueError),
            (True, TypeError),
            ([0.1], TypeError),
        ],
    ),
    "discharge_delta": (
        [None, 0.02, "standard"],
        [(0.0, ValueError), (math.nan, ValueError), ("x", ValueError), ({}, TypeError)],
    ),
    "kernel": (["fast", "plain"], [("turbo", ValueError), ("", ValueError), (1, TypeError)]),
    "move_order": (["sweeps"], [("lowest", ValueError), (None, TypeError)]),
    "support_loss": (["keep", "fall"], [("re-derive", ValueError), (0, TypeError)]),
    "roll_arc": (["centre", "contact"], [("center", ValueError), (2.0, TypeError)]),
    "exit_rule": (["at_base", "fall_through"], [("through", ValueError), (1, TypeError)]),
    "scale_from": (
        [0.0, 0.5, 0.25, 0],
        [(0.6, ValueError), (-0.1, ValueError), (math.nan, ValueError), ("0", TypeError), (False, TypeError)],
    ),
    "mc_loops": (
        [0, 20, 40, np.int64(15), granjam.model.MAX_MC_LOOPS],
        [
            (-1, ValueError),
            (2**32, ValueError),
            (granjam.model.MAX_MC_LOOPS + 1, ValueError),
            (1.5, TypeError),
            (True, TypeError),
            ("20", TypeError),
        ],
    ),
    "mc_order": (["index", "shuffled"], [("random", ValueError), (None, TypeError)]),
    "mc_step": (["length", "area", "axes"], [("box", ValueError), (1, TypeError)]),
}


def test_every_field_is_covered():
    assert set(FIELDS) == set(Model().to_dict())


@pytest.mark.parametrize("field", sorted(FIELDS))
def test_good_values_are_accepted(field):
    for value in FIELDS[field][0]:
        m = Model(**{field: value})
        assert m.replace(**{field: value}) == m


@pytest.mark.parametrize("field", sorted(FIELDS))
def test_bad_values_raise_naming_the_field(field):
    for value, exc in FIELDS[field][1]:
        with pytest.raises(exc, match=field):
            Model(**{field: value})
        with pytest.raises(exc, match=field):
            Model().replace(**{field: value})


def test_rule_errors_list_the_allowed_names():
    with pytest.raises(ValueError, match=r"roll_arc must be one of \('centre', 'contact'\)"):
        Model(roll_arc="edge")


def test_unknown_fields_and_combinations():
    with pytest.raises(ValueError, match="unknown model field.*'dleta'"):
        Model().replace(dleta=0.1)
    with pytest.raises(ValueError, match="unknown model field"):
        Model.from_dict({"delta": 0.1, "colour": "red"})
    with pytest.raises(TypeError):
        Model.from_dict([("delta", 0.1)])
    with pytest.raises(ValueError, match="move_order='sweeps'"):
        Model(move_order="random")  # the default fast kernel needs sweeps
    assert Model(move_order="random", kernel="plain").move_order == "random"


def test_defaults_come_from_the_core_and_levels_resolve():
    assert Model().to_dict() == granjam._core.default_model()
    assert Model(delta="paper") == Model(delta=0.0062) == Model()
    assert Model(delta=1).delta == 1.0 and isinstance(Model(delta=1).delta, float)
    assert Model(discharge_delta="draft").discharge_step == 0.05
    assert Model(delta=0.02).discharge_step == 0.02


def test_frozen_equality_hash_and_key():
    a, b = Model(kernel="plain", mc_loops=40), Model(mc_loops=40, kernel="plain")
    assert a == b and hash(a) == hash(b) and a.key == b.key and len(a.key) == 16
    assert a != Model() and a.key != Model().key
    with pytest.raises(dataclasses.FrozenInstanceError):
        a.delta = 0.1
    assert len({Model(), Model(), a}) == 2


def test_repr_lists_only_what_differs_from_the_defaults():
    assert repr(Model()) == "Model()"
    assert repr(Model(kernel="plain", delta="draft")) == "Model(delta=0.05, kernel='plain')"


MODELS = st.builds(
    Model,
    delta=st.floats(1e-5, 5.0) | st.sampled_from(list(granjam.ACCURACY_LEVELS)),
    discharge_delta=st.none() | st.floats(1e-5, 5.0),
    kernel=st.sampled_from(["fast", "plain"]),
    support_loss=st.sampled_from(["keep", "fall"]),
    roll_arc=st.sampled_from(["centre", "contact"]),
    exit_rule=st.sampled_from(["at_base", "fall_through"]),
    scale_from=st.floats(0.0, 0.5),
    mc_loops=st.integers(0, granjam.model.MAX_MC_LOOPS),
    mc_order=st.sampled_from(["index", "shuffled"]),
    mc_step=st.sampled_from(["length", "area", "axes"]),
)


@settings(max_examples=200, deadline=None)
@given(MODELS)
def test_round_trips_keep_equality_and_key(m):
    for back in (Model.from_dict(m.to_dict()), Model.from_toml(m.to_toml()), Model.from_json(m.to_json())):
        assert back == m and back.key == m.key


def test_bad_text_is_a_value_error():
    with pytest.raises(ValueError, match="TOML"):
        Model.from_toml("delta = = 1")
    with pytest.raises(ValueError, match="JSON"):
        Model.from_json("{delta")
    with pytest.raises(ValueError, match="kernel"):
        Model.from_toml('kernel = "turbo"')
    with pytest.raises(TypeError):
        Model.from_toml(b"delta = 0.1")


def test_presets():
    assert Model.preset("natural") == Model()
    assert Model().presets == ("natural", "unac2012") and Model(mc_loops=21).presets == ()
    assert "natural" in granjam.PRESETS
    with pytest.raises(ValueError, match="natural"):
        Model.preset("nope")


# ---------------------------------------------------------------------------
# The new rule variants: the Rust plain kernel and the reference agree bit for bit
# ---------------------------------------------------------------------------

VARIANTS = [
    dict(roll_arc="contact"),
    dict(mc_order="shuffled"),
    dict(mc_step="area"),
    dict(mc_step="axes"),
    dict(roll_arc="contact", support_loss="fall", mc_step="axes", mc_order="shuffled"),
    dict(roll_arc="contact", move_order="random"),
    dict(exit_rule="fall_through"),
    dict(exit_rule="fall_through", move_order="random", support_loss="fall"),
]


def assert_same(a, b):
    np.testing.assert_allclose(a.positions, b.positions, rtol=0, atol=1e-9)
    np.testing.assert_array_equal(a.supports, b.supports)


@pytest.mark.parametrize("variant", VARIANTS, ids=lambda v: ",".join(f"{k}={x}" for k, x in v.items()))
@pytest.mark.parametrize("seed", [0, 1])
def test_variants_match_the_reference_bit_for_bit(variant, seed):
    model = Model(delta=0.03, kernel="plain", **variant)
    pos = granjam.random_initial(40, 6.0, seed=seed)
    rust, rust_stats = granjam.deposit(pos, 6.0, model, seed, stats=True)
    ref, ref_stats = reference.deposit(pos, 6.0, model, seed, stats=True)
    assert_same(rust, ref)
    assert rust_stats == ref_stats
    for k, gamma in enumerate([0.4, 1.0]):
        rust = granjam.tap(rust, gamma, model=model, seed=10 * seed + k)
        ref = reference.tap(ref, gamma, model=model, seed=10 * seed + k)
        assert_same(rust, ref)
    a = granjam.discharge(rust, 2.5, model=model, seed=seed)
    b = reference.discharge(rust, 2.5, model=model, seed=seed)
    assert_same(a.packing, b.packing)
    assert a.exited.tolist() == b.exited.tolist() and a.blocking_arch.tolist() == b.blocking_arch.tolist()


def test_variants_change_the_dynamics():
    # Each variant is a different rule, not a relabelling: the same seed gives another packing.
    pos = granjam.random_initial(60, 7.0, seed=4)
    base = granjam.deposit(pos, 7.0, Model(delta=0.03, kernel="plain"), 1)
    tapped = granjam.tap(base, 0.7, model=Model(delta=0.03, kernel="plain"), seed=2)
    for variant in VARIANTS[:4]:  # the tap rules
        other = granjam.tap(base, 0.7, model=Model(delta=0.03, kernel="plain", **variant), seed=2)
        assert other != tapped, variant


def test_contact_arc_rolls_twice_as_far_per_step():
    # One disk resting on a single pinned neighbour, just off its top: with the
    # centre-arc rule each roll step turns the centre by delta, with the contact arc by
    # 2 delta, so reaching the base takes about half the roll steps.
    pos = [[5.0, 0.5], [5.05, 1.5 - 1e-12]]
    rolls = {}
    for arc in ("centre", "contact"):
        p, stats = granjam.deposit(pos, 10.0, Model(delta=0.01, kernel="plain", roll_arc=arc), 0, stats=True)
        p.check_deposited()
        rolls[arc] = stats["rolls"]
    assert rolls["contact"] == pytest.approx(rolls["centre"] / 2, abs=2)


# ---------------------------------------------------------------------------
# exit_rule: when a disk falling through the opening leaves
# ---------------------------------------------------------------------------


def test_keys_recorded_before_exit_rule_existed_still_hold():
    # The key of the defaults was fixed before exit_rule was a field (it is pinned in
    # docs/data study records); a later field at its default is left out of it.
    assert Model().key == "eb586a85d3c5a66f"
    assert "exit_rule" not in Model().canonical() and "exit_rule" in Model().to_dict()
    assert Model(exit_rule="fall_through").key != Model().key


def one_disk_over_the_opening(exit_rule, delta=0.01):
    p = granjam.Packing([[5.0, 0.5]], [[granjam.BASE, granjam.NONE]], 10.0)
    return granjam.discharge(p, 2.0, model=Model(delta=delta, kernel="plain", exit_rule=exit_rule), seed=0)


def test_a_disk_falling_through_takes_one_diameter_of_falls_to_leave():
    # at_base: it leaves on its first move. fall_through: it falls a diameter, delta by
    # delta, and leaves on the k-th move, the first that would take its centre from
    # y = 0.5 to y <= -0.5: k = ceil(1 / delta) = 34 for delta = 0.03.
    at_base = one_disk_over_the_opening("at_base", delta=0.03)
    through = one_disk_over_the_opening("fall_through", delta=0.03)
    assert at_base.avalanche_size == through.avalanche_size == 1
    assert not at_base.jammed and not through.jammed
    assert at_base.moves == 1
    assert through.moves == math.ceil(1.0 / 0.03) == 34


def test_a_disk_passing_through_is_an_obstacle_but_no_support():
    # Disk 2 rests on disks 0 and 1, both on the base over the opening. They fall
    # through; disk 2 falls after them, touching them but resting on neither (it would
    # roll off sideways if it did), and leaves last. The reference agrees.
    h = 0.5 + math.sqrt(1.0 - 0.55**2)
    p = granjam.Packing([[4.45, 0.5], [5.55, 0.5], [5.0, h]], [[granjam.BASE, granjam.NONE]] * 2 + [[0, 1]], 10.0)
    model = Model(delta=0.02, kernel="plain", exit_rule="fall_through")
    out = granjam.discharge(p, 2.0, model=model, seed=3)
    ref = reference.discharge(p, 2.0, model=model, seed=3)
    assert out.exited.tolist() == ref.exited.tolist()
    assert sorted(out.exited[:2].tolist()) == [0, 1] and out.exited[2] == 2
    # 49 falls each for disks 0 and 1 (ceil(1 / 0.02) = 50 moves each, the last one the
    # exit), and disk 2 needs more than its 1 + h / 0.02 free-fall steps: it waits behind them.
    assert out.moves > 2 * 50 + 50


@pytest.mark.parametrize("seed", range(4))
def test_fall_through_leaves_valid_packings_with_both_kernels(seed):
    pos = granjam.random_initial(300, 12.0, seed=seed)
    for kernel in ("plain", "fast"):
        model = Model(delta=0.02, kernel=kernel, exit_rule="fall_through")
        packing = granjam.tap(granjam.deposit(pos, 12.0, model, seed), 0.7, model=model, seed=seed)
        for aperture in (1.5, 2.0, 3.0):
            out = granjam.discharge(packing, aperture, model=model, seed=seed)
            out.packing.check_deposited()  # every disk stable, no overlap, in the box
            assert out.avalanche_size + len(out.packing) == len(packing)
            assert out.packing.positions[:, 1].min() >= 0.5 - 1e-9


def test_the_unac2012_preset_pins_its_rules():
    # Every rule of the preset is a reading of the paper's words (docs/reference/model.md,
    # "Presets"); changing one is a change of the preset, to be justified there.
    m = Model.preset("unac2012")
    assert m.to_dict() == dict(
        delta=0.0062, discharge_delta=None, kernel="fast", move_order="sweeps", support_loss="keep",
        roll_arc="centre", exit_rule="at_base", scale_from=0.0, mc_loops=20, mc_order="index", mc_step="length",
    )  # fmt: skip
    assert m.key == Model().key == "eb586a85d3c5a66f"


def test_reproduce_runs_the_unac2012_preset_unless_told_otherwise():
    from granjam.cli import REPRODUCE_PRESET, build_parser, model_from_args

    assert REPRODUCE_PRESET == "unac2012"
    args = build_parser().parse_args(["reproduce", "--out", "x"])
    assert model_from_args(args) == Model.preset("unac2012")
    args = build_parser().parse_args(["reproduce", "--out", "x", "--model", "natural", "--set", "mc_loops=25"])
    assert model_from_args(args) == Model(mc_loops=25)
    with pytest.raises(SystemExit, match="preset name"):
        model_from_args(build_parser().parse_args(["reproduce", "--out", "x", "--model", "nope"]))


# About 10 s alone (120 taps of 1500 disks); over 60 s was seen with five jobs on the 2 cores.
@pytest.mark.timeout(240)
def test_unac2012_preset_at_small_scale_agrees_with_its_full_run():
    # The preset's full paper-scale run (docs/notebook/rules-study.md, "Table 1 in full"; chains
    # docs/data/paper_natural, the same bits): at Gamma = 1.0, phi = 0.7531 +- 0.0001 and
    # <s> at D = 2.0 is 5.9 +- 0.2, against the paper's 0.7354 and 47. A short run of the
    # preset must land on granjam's numbers, not on the paper's: 60 + 60 taps (the
    # disordered branch forgets its start within a few taps) and 15 discharges.
    model = Model.preset("unac2012")
    ens = granjam.steady_state(1.0, equilibration_taps=60, production_taps=60, save_every=4, seed=5, model=model)
    phi = ens.summary()["phi"]
    assert abs(phi - 0.7531) < 0.004, phi
    s = granjam.discharges(ens.packings, [2.0], model=model.replace(discharge_delta="standard"), seed=5)["s"]
    assert s.mean() < 15.0, s.mean()  # granjam's 5.9 +- 1.5 here; the paper's 47 would fail

"""granjam.Protocol: the tapping protocol as one frozen, validated value, and the
shorthand keywords that build one in one place."""

from __future__ import annotations

import numpy as np
import pytest

import granjam
from granjam import Model, Protocol

SMALL = dict(n=40, equilibration_taps=2, production_taps=4, save_every=2, replicas=2, seed=5)


def test_the_default_is_the_papers_protocol():
    p = Protocol()
    assert (p.n, p.equilibration_taps, p.production_taps, p.save_every, p.replicas) == (1500, 1000, 5000, 10, 1)
    assert p == Protocol.paper() == granjam.paper.PROTOCOL == Protocol.scale("paper")
    assert (p.total_taps, p.saves_per_replica, p.packings) == (6000, 500, 500)
    assert [p.phase(t) for t in (0, 1, 1000, 1001)] == ["initial", "equilibration", "equilibration", "production"]


def test_round_trips_and_key():
    p = Protocol(**SMALL)
    assert Protocol.from_dict(p.to_dict()) == p
    assert Protocol.from_json(p.to_json()) == p
    assert Protocol.from_toml(p.to_toml()) == p
    assert p.key == Protocol(**SMALL).key and p.key != p.replace(seed=6).key
    assert repr(p).startswith("Protocol(n=40")
    with pytest.raises(AttributeError):
        p.n = 3  # frozen


@pytest.mark.parametrize(
    "fields,exc,match",
    [
        (dict(save_every=11, production_taps=10), ValueError, "save_every"),
        (dict(production_taps=0), ValueError, "production_taps"),
        (dict(replicas=0), ValueError, "replicas"),
        (dict(n=-1), ValueError, "n must be >= 0"),
        (dict(n=1.5), TypeError, "n must be an integer"),
        (dict(seed=-1), ValueError, "seed"),
        (dict(initial_packing=0.6), ValueError, "initial_packing"),
        (dict(margin=float("nan")), ValueError, "margin"),
        (dict(margin="2"), TypeError, "margin"),
        (dict(equilibration_taps=2**32), ValueError, "equilibration_taps"),
    ],
)
def test_bad_fields_are_refused_by_name(fields, exc, match):
    with pytest.raises(exc, match=match):
        Protocol(**fields)


def test_unknown_fields_are_refused():
    with pytest.raises(ValueError, match="unknown protocol field"):
        Protocol().replace(taps=3)
    with pytest.raises(ValueError, match="unknown protocol field"):
        Protocol.from_dict({"n": 3, "width": 2.0})
    with pytest.raises(ValueError, match="scale must be one of"):
        Protocol.scale("huge")


def test_a_protocol_and_its_keywords_run_the_same_chains():
    """The keyword shorthand builds the same Protocol: the same bits."""
    model = Model(delta=0.05, mc_loops=5)
    by_value = granjam.steady_state(0.6, Protocol(**SMALL), 6.0, model, threads=1)
    by_keywords = granjam.steady_state(0.6, width=6.0, model=model, threads=1, **SMALL)
    assert by_value.protocol == by_keywords.protocol == Protocol(**SMALL)
    assert by_value.scene == granjam.Scene(6.0)
    for a, b in zip(by_value.packings, by_keywords.packings):
        assert np.array_equal(a.positions, b.positions) and np.array_equal(a.supports, b.supports)
    # Keywords replace fields of a given protocol.
    more = granjam.steady_state(0.6, Protocol(**SMALL), 6.0, model, threads=1, production_taps=6)
    assert more.protocol == Protocol(**SMALL).replace(production_taps=6)
    assert len(more.packings) == 2 * 3


def test_the_study_spec_is_three_values():
    spec = granjam.StudySpec(protocol=Protocol(**SMALL), scene=6.0, gammas=(0.5,), openings=[2.0])
    assert spec.protocol == Protocol(**SMALL) and spec.scene == granjam.Scene(6.0)
    assert (spec.n, spec.width, spec.seed, spec.apertures) == (40, 6.0, 5, (2.0,))
    same = granjam.StudySpec(width=6.0, gammas=(0.5,), apertures=[2.0], **SMALL)
    assert same == spec and same.key == spec.key
    with pytest.raises(ValueError, match="unknown study field"):
        granjam.StudySpec(taps=3)


def test_a_study_and_an_ensemble_share_one_series_table(tmp_path):
    """The study's units run through tapping.run_segments: the same chains, the same table."""
    model = Model(delta=0.05, mc_loops=5)
    protocol = Protocol(n=40, equilibration_taps=1, production_taps=4, save_every=2, replicas=1, seed=2)
    spec = granjam.StudySpec(model=model, scene=6.0, protocol=protocol, gammas=(0.6,), openings=[2.0], segment_taps=2)
    study = granjam.run_study(tmp_path / "s", spec, threads=1, progress=False)
    ens = granjam.steady_state(0.6, protocol, 6.0, model, threads=1)
    assert list(study.series.columns) == list(ens.series.columns)
    assert study.series.equals(ens.series)
    assert study.packings_of(0.6)[0] == ens.packings[0] and study.packings_of(0.6)[0].scene == granjam.Scene(6.0)

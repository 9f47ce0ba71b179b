"""The statistics of sequences of avalanches (issue 32, item 5): p(s) in logarithmic bins,
the correlation of successive avalanches within each sequence, the flow rate, the
likelihood-ratio test of exponential against power-law tails, on samples of known law,
and the Flow methods over the steady avalanches."""

from __future__ import annotations

import builtins
import importlib.util

import numpy as np
import pandas as pd
import pytest

import granjam
from granjam import stats

HAS_POWERLAW = importlib.util.find_spec("powerlaw") is not None


def geometric_sizes(rate: float, n: int, seed: int) -> np.ndarray:
    """Avalanches of a constant jam probability per disk: P(S = s) = h (1 - h)^s, s >= 0,
    with h = 1 - exp(-rate) (a discrete exponential of rate ``rate``)."""
    h = 1.0 - np.exp(-rate)
    return np.random.default_rng(seed).geometric(h, n) - 1


def pareto_sizes(alpha: float, n: int, seed: int) -> np.ndarray:
    """The discrete power law (Zipf) P(S = s) = s^-alpha / zeta(alpha), s >= 1."""
    return np.random.default_rng(seed).zipf(alpha, n).astype(np.int64)


def ar1(phi: float, n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    e = rng.normal(size=n + 200)
    x = np.zeros(n + 200)
    for i in range(1, n + 200):
        x[i] = phi * x[i - 1] + e[i]
    return x[200:]  # the start from 0 dropped


# -- p(s) ---------------------------------------------------------------------------------


def test_log_bins_hold_every_jammed_avalanche_once_with_zeros_apart_and_run_outs_counted_apart():
    s = geometric_sizes(0.05, 3000, seed=1)
    jammed = np.random.default_rng(2).random(3000) > 0.1
    pdf = stats.log_binned_pdf(s, jammed, bins_per_decade=5)
    assert pdf["count"].sum() == jammed.sum() and pdf["ran_out"].sum() == (~jammed).sum()
    assert np.isclose((pdf["pdf"] * pdf["width"]).sum(), 1.0)
    # s = 0 in its own bin [0, 1), then the logarithmic edges of five a decade.
    assert (pdf["s_from"].iloc[0], pdf["s_to"].iloc[0]) == (0, 1)
    assert pdf["count"].iloc[0] == np.sum(jammed & (s == 0))
    assert pdf["s_from"].tolist()[:10] == [0, 1, 2, 3, 6, 10, 15, 25, 39, 63]
    assert (pdf["s_to"].iloc[:-1].to_numpy() == pdf["s_from"].iloc[1:].to_numpy()).all()
    assert pdf["s_to"].iloc[-1] > s.max() and pdf["s_from"].iloc[-1] <= s.max()
    # Each bin's density is its count over (jammed × width), with the counting error.
    row = pdf.iloc[6]
    inside = jammed & (s >= row["s_from"]) & (s < row["s_to"])
    assert row["count"] == inside.sum() and row["pdf"] == inside.sum() / (jammed.sum() * row["width"])
    assert np.isclose(row["pdf_err"], np.sqrt(inside.sum()) / (jammed.sum() * row["width"]))


def test_log_bins_recover_a_geometric_law():
    rate = 0.05
    s = geometric_sizes(rate, 4000, seed=3)
    pdf = stats.log_binned_pdf(s)
    # The law's mean density over each bin, against the measured within 4 errors.
    h = 1.0 - np.exp(-rate)
    for row in pdf[pdf["count"] >= 30].itertuples():
        k = np.arange(row.s_from, row.s_to)
        expected = np.mean(h * (1 - h) ** k)
        assert abs(row.pdf - expected) < 4 * row.pdf_err, (row, expected)


def test_log_binned_pdf_refuses_bad_input_by_name():
    with pytest.raises(ValueError, match="s must be >= 0"):
        stats.log_binned_pdf([1, -2])
    with pytest.raises(ValueError, match="whole numbers"):
        stats.log_binned_pdf([1.5, 2.0])
    with pytest.raises(TypeError, match="bins_per_decade"):
        stats.log_binned_pdf([1, 2], bins_per_decade=2.5)
    with pytest.raises(ValueError, match="bins_per_decade must be >= 1"):
        stats.log_binned_pdf([1, 2], bins_per_decade=0)
    with pytest.raises(ValueError, match="at least one jammed"):
        stats.log_binned_pdf([1, 2], [False, False])
    with pytest.raises(TypeError, match="jammed must be booleans"):
        stats.log_binned_pdf([1, 2], [1, 0])
    assert stats.log_binned_pdf([0, 0])["count"].tolist() == [2]


# -- correlation of successive avalanches ------------------------------------------------------


def test_an_ar1_series_gives_its_correlations_within_error():
    phi = 0.5
    x = np.concatenate([ar1(phi, 1000, seed) for seed in range(4)])
    c = stats.lag_correlation(x, lags=(1, 2, 5), groups=np.repeat(np.arange(4), 1000), block=20)
    assert c["lag"].tolist() == [1, 2, 5] and c["pairs"].tolist() == [3996, 3992, 3980]
    for row in c.itertuples():
        assert abs(row.correlation - phi**row.lag) < 3 * row.correlation_err, row
    # The block error sees the AR(1)'s variance of r(1), (1 - phi^2) / n (Bartlett), not 0.
    assert 0.6 < c["correlation_err"].iloc[0] / np.sqrt((1 - phi**2) / 4000) < 1.6
    assert np.isclose(c["white_err"].iloc[0], 1 / np.sqrt(3996))


def test_independent_avalanches_give_no_correlation_and_sequences_are_never_paired():
    rng = np.random.default_rng(5)
    # Two silos of very different means, each of independent avalanches: pooled as one
    # sequence the spread of means would read as a strong correlation.
    a, b = rng.exponential(10, 1500), 200 + rng.exponential(10, 1500)
    groups = np.repeat([7, 3], 1500)
    c = stats.lag_correlation(np.concatenate([a, b]), lags=1, groups=groups).iloc[0]
    assert abs(c["correlation"]) < 3 * c["white_err"] and c["pairs"] == 2998
    assert stats.lag_correlation(np.concatenate([a, b]), lags=1)["correlation"].iloc[0] > 0.9
    # The rows of a group need not be contiguous: interleaved they give the same pairs.
    order = np.argsort(np.r_[np.arange(1500) * 2, np.arange(1500) * 2 + 1], kind="stable")
    mixed = stats.lag_correlation(np.concatenate([a, b])[order], lags=1, groups=groups[order]).iloc[0]
    assert np.isclose(mixed["correlation"], c["correlation"])


def test_lag_correlation_refuses_bad_input_by_name():
    with pytest.raises(ValueError, match="lags must be >= 1"):
        stats.lag_correlation([1, 2, 3], lags=(0,))
    with pytest.raises(TypeError, match="lags must be"):
        stats.lag_correlation([1, 2, 3], lags="1")
    with pytest.raises(ValueError, match="groups must give one label per"):
        stats.lag_correlation([1, 2, 3], groups=[0, 1])
    with pytest.raises(ValueError, match="s must be finite"):
        stats.lag_correlation([1, np.nan, 3])
    with pytest.raises(ValueError, match="s is empty"):
        stats.lag_correlation([])
    with pytest.raises(TypeError, match="s must be numbers"):
        stats.lag_correlation(["a", "b"])
    with pytest.raises(ValueError, match="block must be >= 1"):
        stats.lag_correlation([1, 2, 3], block=0)
    # A lag longer than every sequence has no pair: NaN, not an error.
    assert np.isnan(stats.lag_correlation([1, 2, 3], lags=5)["correlation"].iloc[0])


# -- flow rate -----------------------------------------------------------------------------------


def test_the_flow_rate_is_disks_over_time_with_the_error_of_the_ratio():
    rng = np.random.default_rng(7)
    # Exits of a Poisson flow of rate 2: n disks in a time t of a Gamma(n, 1/2).
    n = rng.integers(5, 200, 2000).astype(float)
    t = rng.gamma(n, 0.5)
    table, rate, err = stats.flow_rate(n, t)
    assert np.allclose(table["rate"], n / t) and abs(rate - 2.0) < 3 * err and 0 < err < 0.02
    assert rate == n.sum() / t.sum()
    # No duration: no rate of its own, nothing added to the overall.
    table, rate, _ = stats.flow_rate([3, 4, 1], [1.0, 2.0, 0.0])
    assert np.isnan(table["rate"].iloc[2]) and rate == 7 / 3
    with pytest.raises(ValueError, match="duration must be >= 0"):
        stats.flow_rate([1], [-1.0])
    with pytest.raises(ValueError, match="disks must be >= 0"):
        stats.flow_rate([-1], [1.0])
    with pytest.raises(ValueError, match="one length"):
        stats.flow_rate([1, 2], [1.0])


# -- tail test ------------------------------------------------------------------------------------


def test_exponential_samples_prefer_the_exponential_and_recover_its_rate():
    pytest.importorskip("powerlaw")
    result = stats.tail_test(geometric_sizes(0.05, 3000, seed=11))
    assert result.R < 0 and result.p < 0.01 and result.preferred() == "exponential"
    assert abs(result.lambda_ - 0.05) < 0.01 and result.n == np.sum(geometric_sizes(0.05, 3000, seed=11) >= 1)
    assert result.n_tail <= result.n and result.xmin >= 1 and result.notes == ()
    # A tail of mean 200 disks: powerlaw flags any rate below 0.01 as at the edge of its
    # range, a false alarm the result leaves out.
    wide = stats.tail_test(geometric_sizes(0.005, 2000, seed=14), xmin=1)
    assert wide.preferred() == "exponential" and abs(wide.lambda_ - 0.005) < 0.0005 and wide.notes == ()


def test_pareto_samples_prefer_the_power_law_and_recover_its_exponent():
    pytest.importorskip("powerlaw")
    result = stats.tail_test(pareto_sizes(2.5, 3000, seed=12), xmin=1)
    assert result.R > 0 and result.p < 0.01 and result.preferred() == "power_law"
    # The MLE of alpha over n = 3000: error (alpha - 1) / sqrt(n) = 0.03.
    assert result.xmin == 1 and result.n_tail == 3000 and abs(result.alpha - 2.5) < 0.1
    # With xmin the package's, the tail still prefers the power law.
    assert stats.tail_test(pareto_sizes(2.5, 3000, seed=12)).preferred() == "power_law"
    with pytest.raises(AttributeError):
        result.R = 0.0  # frozen


def test_run_outs_and_zeros_stay_out_of_the_tail_test():
    pytest.importorskip("powerlaw")
    s = geometric_sizes(0.05, 500, seed=13)
    jammed = np.ones(len(s), dtype=bool)
    jammed[:50] = False
    with_run_outs = stats.tail_test(np.r_[s, np.full(40, 10_000)], jammed=np.r_[jammed, np.zeros(40, dtype=bool)])
    assert with_run_outs == stats.tail_test(s, jammed=jammed)
    assert with_run_outs.n == np.sum(jammed & (s >= 1))


def test_tail_test_refuses_bad_input_by_name():
    pytest.importorskip("powerlaw")
    with pytest.raises(ValueError, match="at least 10 jammed avalanches of s >= 1"):
        stats.tail_test([0, 0, 1, 2, 3])
    with pytest.raises(ValueError, match="more than one size"):
        stats.tail_test([4] * 20)
    with pytest.raises(ValueError, match="xmin must be a number >= 1"):
        stats.tail_test(np.arange(1, 30), xmin=0.5)
    with pytest.raises(TypeError, match="xmin must be a number"):
        stats.tail_test(np.arange(1, 30), xmin="3")
    with pytest.raises(ValueError, match="s >= xmin = 25"):
        stats.tail_test(np.arange(1, 30), xmin=25)


def test_without_powerlaw_the_tail_test_names_the_extra(monkeypatch):
    real = builtins.__import__

    def no_powerlaw(name, *args, **kwargs):
        if name == "powerlaw":
            raise ImportError("No module named 'powerlaw'")
        return real(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_powerlaw)
    with pytest.raises(ImportError, match=r"granjam\[flows\]"):
        stats.tail_test(np.arange(1, 30))
    # The report's table says why it has no test instead of failing.
    from granjam.report.tables import flow_table

    t = _avalanches_table(geometric_sizes(0.05, 100, seed=1))
    row = flow_table(t, "none").iloc[0]
    assert np.isnan(row["tail_R"]) and "powerlaw" in row["tail"]


# -- on a Flow and in the report's table ---------------------------------------------------------------


@pytest.fixture(scope="module")
def small_flow():
    model = granjam.Model(delta=0.05)
    packing = granjam.deposit(granjam.random_initial(120, 8.0, seed=1), 8.0, model, seed=1)
    return granjam.flow(packing, 3.0, avalanches=40, model=model, seed=3)


def test_flow_methods_are_the_stats_of_the_steady_avalanches(small_flow):
    f = small_flow
    steady = f.steady
    s, jammed = steady["s"].to_numpy(), (steady["ended"] == "jammed").to_numpy()
    pd.testing.assert_frame_equal(f.pdf(), stats.log_binned_pdf(s, jammed))
    pd.testing.assert_frame_equal(f.correlation(lags=(1, 3)), stats.lag_correlation(s, lags=(1, 3)))
    # The rate over the exits: s - 1 disks between the first and the last exit.
    table, rate, err = f.rate()
    first = f.exits.groupby("avalanche")["sweep"].agg(["min", "max"])
    big = steady[steady["s"] >= 2]
    sweeps = (first.loc[big["avalanche"], "max"] - first.loc[big["avalanche"], "min"]).to_numpy()
    assert np.isclose(rate, (big["s"] - 1).sum() / (sweeps.sum() * f.model.discharge_step)) and err > 0
    assert table["avalanche"].tolist() == steady["avalanche"].tolist()
    _, whole, _ = f.rate("whole")
    assert np.isclose(whole, s.sum() / steady["time"].sum())
    _, opening, _ = f.rate("opening")
    assert np.isclose(opening, s.sum() / (steady["last_exit"].sum() * f.model.discharge_step))
    with pytest.raises(ValueError, match="interval must be one of"):
        f.rate("sweeps")
    if HAS_POWERLAW:
        assert f.tail_test() == stats.tail_test(s, jammed=jammed)


def _avalanches_table(s_a, s_b=None, ended_b=None) -> pd.DataFrame:
    """A study's avalanches table of one cell: sequence 0 of sizes ``s_a`` (jammed), and
    optionally sequence 5 of ``s_b`` ending as ``ended_b``."""
    parts = [pd.DataFrame({"packing": 0, "avalanche": np.arange(len(s_a)), "s": s_a, "ended": "jammed"})]
    if s_b is not None:
        parts.append(pd.DataFrame({"packing": 5, "avalanche": np.arange(len(s_b)), "s": s_b, "ended": ended_b}))
    t = pd.concat(parts, ignore_index=True)
    return t.assign(gamma=1.0, D=2.5, item="2.5@4.0")


def test_the_flow_table_has_the_survival_correlation_and_tail_test_per_cell():
    from granjam.report.tables import flow_table

    a, b = geometric_sizes(0.05, 300, seed=21), 100 + geometric_sizes(0.05, 300, seed=22)
    ended = np.where(np.arange(300) % 30 == 0, "ran_out", "jammed")
    row = flow_table(_avalanches_table(a, b, ended), "none").iloc[0]
    s, jammed = np.r_[a, b], np.r_[np.ones(300, dtype=bool), ended == "jammed"]
    assert row["s_median"] == stats.kaplan_meier_median(s, jammed)
    # Lag 1 within each sequence: the two means (about 20 and 120) are not a correlation.
    c = stats.lag_correlation(s, lags=1, groups=np.repeat([0, 1], 300), block=10).iloc[0]
    assert row["lag1"] == c["correlation"] and row["lag1_err"] == c["correlation_err"] and abs(row["lag1"]) < 0.2
    if HAS_POWERLAW:
        test = stats.tail_test(s, jammed=jammed)
        assert (row["tail_R"], row["tail_p"], row["tail_n"]) == (test.R, test.p, test.n_tail)
        assert row["tail"] == test.preferred()
    # The flow rate needs the model's step: s over last_exit sweeps × δ, the sequences' blocks.
    assert np.isnan(row["rate"])
    timed = _avalanches_table([3, 5, 1, 2]).assign(last_exit=[30, 40, 10, 20])
    row_timed = flow_table(timed, "none", delta=0.1).iloc[0]
    assert np.isclose(row_timed["rate"], 11 / 10.0)
    # Too few for a tail test: NaN, and the table says why.
    few = flow_table(_avalanches_table([3, 5, 1, 2]), "none").iloc[0]
    assert np.isnan(few["tail_R"]) and few["tail"].startswith("too few") and few["s_median"] == 2

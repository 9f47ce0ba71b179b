"""Standard errors for correlated chains, and the statistics of discharges that can run out.

Successive packings of a tapping chain are correlated (in the ordered regime their lag-1
autocorrelation at 5 taps is 0.75–0.95), so the standard error of their mean must come
from means of blocks of successive packings, which are much closer to independent.

A discharge ends with ``s`` disks out either in a jam (``jammed``) or because the silo ran
out of disks that can reach the opening; then ``s`` is cut by the silo, a *censored*
observation: the avalanche would have been at least ``s``. The jam probability per disk,
the hazard h(k) = P(the flow stops with k disks out | it reached k disks out), is then the
observable that does not depend on the silo's size, and the mean of ``s`` is not.
Convention (used throughout): a discharge that jammed with ``s`` disks out was at risk at
k = 0, ..., s and jammed at s; one that ran out with ``s`` out was at risk at
k = 0, ..., s - 1 (with every disk out, or none left that can reach the opening, it can
no longer jam).

The statistics of a sequence of avalanches (issue 32) are here too: p(s) in logarithmic
bins (:func:`log_binned_pdf`), the correlation of successive avalanches within each
sequence (:func:`lag_correlation`), the flow rate (:func:`flow_rate`) and the comparison
of exponential and power-law tails (:func:`tail_test`, which needs the optional
``powerlaw`` package: ``pip install granjam[flows]``)."""

from __future__ import annotations

import numbers
import operator
import warnings
from dataclasses import dataclass

import numpy as np
import pandas as pd

__all__ = [
    "TAIL_MINIMUM",
    "TailTest",
    "block_means",
    "block_sem",
    "censored_mean",
    "flow_rate",
    "hazard",
    "kaplan_meier",
    "kaplan_meier_median",
    "lag_correlation",
    "log_binned_pdf",
    "tail_test",
]


def as_count(value: object, name: str, minimum: int = 0) -> int:
    """An integer >= minimum (bool is not one), as ``granjam._checks.as_count``: this module
    imports nothing of granjam, so that ``tools/docs_tables.py`` can load it as a file with
    numpy and pandas alone."""
    if isinstance(value, bool):
        raise TypeError(f"{name} must be an integer, got bool")
    try:
        value = operator.index(value)
    except TypeError:
        raise TypeError(f"{name} must be an integer, got {type(value).__name__}") from None
    if value < minimum:
        raise ValueError(f"{name} must be >= {minimum}, got {value}")
    return value


def block_means(table: pd.DataFrame, column: str, block: int) -> np.ndarray:
    """Means of ``column`` over runs of ``block`` successive rows (ordered by ``tap``)
    of each ``replica`` of ``table``; an incomplete last run is dropped, and so are the
    NaN values (a block of NaNs gives no mean)."""
    if block < 1:
        raise ValueError(f"block must be >= 1, got {block}")
    means = []
    for _, chain in table.sort_values(["replica", "tap"]).groupby("replica"):
        v = chain[column].to_numpy(dtype=float)
        for k in range(len(v) // block):
            chunk = v[k * block : (k + 1) * block]
            chunk = chunk[~np.isnan(chunk)]
            if len(chunk):
                means.append(chunk.mean())
    return np.array(means)


def block_sem(table: pd.DataFrame, column: str, block: int) -> float:
    """Standard error of the mean of ``column`` from :func:`block_means` (NaN with fewer
    than two blocks). ``block=1`` is the naive standard error of independent rows."""
    means = block_means(table, column, block)
    return float(means.std(ddof=1) / np.sqrt(len(means))) if len(means) > 1 else float("nan")


def _discharges(s, jammed) -> tuple[np.ndarray, np.ndarray]:
    s = np.asarray(s)
    jammed = np.asarray(jammed)
    if s.ndim != 1 or jammed.shape != s.shape:
        raise ValueError(f"s and jammed must be 1-D of one length, got shapes {s.shape} and {jammed.shape}")
    if not len(s):
        raise ValueError("no discharges")
    if jammed.dtype != bool:
        raise TypeError(f"jammed must be booleans, got dtype {jammed.dtype}")
    if not np.issubdtype(s.dtype, np.integer):
        if not np.issubdtype(s.dtype, np.floating) or not np.all(np.isfinite(s)) or np.any(s != np.round(s)):
            raise ValueError("s must be whole numbers of disks")
        s = s.astype(np.int64)
    if np.any(s < 0):
        raise ValueError(f"s must be >= 0, got {s.min()}")
    return s.astype(np.int64), jammed


def _groups(groups, n: int) -> np.ndarray | None:
    if groups is None:
        return None
    groups = np.asarray(groups)
    if groups.shape != (n,):
        raise ValueError(f"groups must give one label per discharge ({n}), got shape {groups.shape}")
    return groups


def _cluster_ratio_err(numerator: np.ndarray, denominator: np.ndarray, labels: np.ndarray) -> float:
    """Standard error of the ratio R = sum(numerator) / sum(denominator) over groups of rows
    (the linearised, cluster-robust variance: sum over groups of (N_g - R D_g)^2 / D^2, times
    G / (G - 1)). A group with little exposure weighs little, as it should; a delete-one
    jackknife of the ratio would give it the weight of a whole chain. NaN with fewer than
    two groups."""
    keys, index = np.unique(labels, return_inverse=True)
    if len(keys) < 2:
        return float("nan")
    num = np.bincount(index, weights=numerator, minlength=len(keys))
    den = np.bincount(index, weights=denominator, minlength=len(keys))
    total = den.sum()
    if total == 0:
        return float("nan")
    ratio = num.sum() / total
    g = len(keys)
    return float(np.sqrt(g / (g - 1) * np.sum((num - ratio * den) ** 2)) / total)


def hazard(s, jammed, edges, groups=None) -> pd.DataFrame:
    """The jam probability per disk out, h(k), averaged over bins of k (disks already out).

    In the bin [a, b) the estimate is the number of jams with a <= s < b over the number of
    (discharge, k) trials at risk with a <= k < b (the module's convention: a discharge that
    ran out is at risk up to s - 1). It is the maximum-likelihood estimate of a hazard that
    is constant in the bin, so the whole range in one bin gives 1 / (1 + ⟨s⟩_censored).

    Parameters
    ----------
    s : array of int
        Disks out at the end of each discharge.
    jammed : array of bool
        Whether each discharge ended in a jam (False: it ran out, ``s`` censored).
    edges : sequence of int
        Increasing bin edges in k; the last bin is [edges[-2], edges[-1]).
    groups : array, optional
        A label per discharge (its chain, or its block of successive packings). Given, the
        error is the larger of the cluster-robust error of the ratio jams / trials over the
        groups, which sees the correlation of discharges within a group and the spread
        between groups, and the binomial error sqrt(h (1 - h) / trials) of independent
        discharges, which the former misses when only a group or two hold the bin's few
        jams; without groups it is the binomial error alone.

    Returns
    -------
    pandas.DataFrame
        One row per bin: ``k_from``, ``k_to``, ``entering`` (discharges that reached
        k_from), ``trials``, ``jams``, ``hazard``, ``hazard_err`` (NaN where no trial).
    """
    s, jammed = _discharges(s, jammed)
    edges = np.asarray(edges)
    if edges.ndim != 1 or len(edges) < 2 or np.any(np.diff(edges) <= 0) or edges[0] < 0:
        raise ValueError(f"edges must be at least two increasing numbers >= 0, got {edges.tolist()}")
    labels = _groups(groups, len(s))
    # the last k at which each discharge was at risk (-1: never, a run-out at s = 0)
    last = np.where(jammed, s, s - 1)

    rows = []
    for a, b in zip(edges[:-1], edges[1:]):
        each_trials = np.clip(np.minimum(last, b - 1) - a + 1, 0, None).astype(float)
        each_jam = (jammed & (s >= a) & (s < b)).astype(float)
        trials, jams = int(each_trials.sum()), int(each_jam.sum())
        h = jams / trials if trials else np.nan
        err = np.sqrt(h * (1 - h) / trials) if trials else np.nan
        if labels is not None and trials:
            err = np.nanmax([err, _cluster_ratio_err(each_jam, each_trials, labels)])
        rows.append(
            {"k_from": int(a), "k_to": int(b), "entering": int(np.sum(last >= a)), "trials": trials, "jams": jams,
             "hazard": h, "hazard_err": err}
        )  # fmt: skip
    return pd.DataFrame(rows)


def kaplan_meier(s, jammed) -> pd.DataFrame:
    """The Kaplan–Meier survival function of the avalanche size with run-outs censored.

    ``survival`` at ``k`` is P(S > k), the probability that the flow is still going with
    k + 1 disks out, from the product over k' <= k of (1 - jams at k' / at risk at k'),
    with Greenwood's error. Without a run-out it is the empirical P(S > k).

    Returns
    -------
    pandas.DataFrame
        One row per k at which a discharge jammed: ``k``, ``at_risk``, ``jams``,
        ``survival``, ``survival_err``.
    """
    s, jammed = _discharges(s, jammed)
    last = np.where(jammed, s, s - 1)
    ks = np.unique(s[jammed])
    rows, surv, greenwood = [], 1.0, 0.0
    for k in ks:
        at_risk = int(np.sum(last >= k))
        jams = int(np.sum(jammed & (s == k)))
        surv *= 1.0 - jams / at_risk
        greenwood += jams / (at_risk * (at_risk - jams)) if at_risk > jams else np.inf
        err = surv * np.sqrt(greenwood) if np.isfinite(greenwood) else 0.0
        rows.append({"k": int(k), "at_risk": at_risk, "jams": jams, "survival": surv, "survival_err": err})
    return pd.DataFrame(rows, columns=["k", "at_risk", "jams", "survival", "survival_err"])


def kaplan_meier_median(s, jammed) -> float:
    """The smallest k with P(S > k) <= 1/2 on the Kaplan–Meier curve (NaN when the curve
    stays above 1/2: the silo ran out before half the avalanches would have ended)."""
    km = kaplan_meier(s, jammed)
    below = km[km["survival"] <= 0.5]
    return float(below["k"].iloc[0]) if len(below) else float("nan")


def censored_mean(s, jammed, groups=None) -> tuple[float, float]:
    """The mean avalanche size with run-outs censored, under a hazard constant in k.

    The maximum-likelihood estimate of a constant hazard from censored discharges is
    h = jams / (jams + sum of s), and the mean of the geometric law it implies is
    (1 - h) / h = sum of s / jams: every disk that left counts, every jam ends one
    avalanche. Without a run-out it is the plain mean. It is exact for a constant hazard
    and an estimate otherwise (a hazard that falls with k, as with an obstacle, makes it
    low); :func:`kaplan_meier` makes no such assumption but cannot see past the silo.

    Parameters
    ----------
    s, jammed, groups
        As for :func:`hazard`. With ``groups`` the error is the larger of the cluster-robust
        error of the ratio over them and the likelihood's; without, the likelihood's, sqrt(⟨s⟩ (1 + ⟨s⟩) / jams) (the geometric law's
        standard deviation over the square root of the jams).

    Returns
    -------
    (float, float)
        The mean and its standard error (NaN, NaN when nothing jammed: the mean is then
        beyond what the silo can show).
    """
    s, jammed = _discharges(s, jammed)
    labels = _groups(groups, len(s))
    jams = int(jammed.sum())
    if jams == 0:
        return float("nan"), float("nan")
    mean = float(s.sum() / jams)
    err = float(np.sqrt(mean * (1.0 + mean) / jams))
    if labels is not None:
        err = float(np.nanmax([err, _cluster_ratio_err(s.astype(float), jammed.astype(float), labels)]))
    return mean, err


def _sizes_of(s, jammed) -> tuple[np.ndarray, np.ndarray]:
    """``s`` and ``jammed`` checked as :func:`hazard` checks them; ``jammed=None``: every
    avalanche jammed."""
    if jammed is None:
        shape = np.shape(s)
        jammed = np.ones(shape, dtype=bool)
    return _discharges(s, jammed)


def log_binned_pdf(s, jammed=None, bins_per_decade: int = 5) -> pd.DataFrame:
    """p(s), the probability per unit s of an avalanche of s disks, in logarithmic bins.

    The bins are of whole numbers of disks: ``[0, 1)`` (the avalanches of no disk at all,
    which no logarithmic bin holds, in a bin of their own), then ``[a_j, a_{j+1})`` with
    ``a_j`` the distinct values of ``floor(10 ** (j / bins_per_decade))`` (1, 2, 3, 6, 10,
    15, 25, 39, 63, 100, ... for 5 a decade) up to the first edge above the largest s.
    Only the avalanches that jammed enter p(s): one that ran out (censored, its s cut by
    the silo) is counted in ``ran_out`` of its bin and nowhere else. So ``sum(pdf *
    width)`` is 1 and ``sum(count)`` the number of jammed avalanches.

    Parameters
    ----------
    s : array of int
        The avalanche sizes (disks out).
    jammed : array of bool, optional
        Whether each avalanche ended in a jam (False: it ran out); default all jammed.
    bins_per_decade : int
        Logarithmic bins per factor 10 of s (>= 1).

    Returns
    -------
    pandas.DataFrame
        One row per bin, empty bins included: ``s_from``, ``s_to`` (the bin holds
        ``s_from <= s < s_to``), ``width`` (``s_to - s_from``, the whole numbers in it),
        ``s_mid`` (the geometric mean of its least and largest s; 0 for the bin of s = 0),
        ``count`` (jammed avalanches in it), ``pdf`` (``count / (jammed avalanches *
        width)``), ``pdf_err`` (the counting error ``sqrt(count) / (jammed * width)``;
        successive avalanches of a sequence may be correlated, :func:`lag_correlation`
        says whether), ``ran_out`` (censored avalanches in it, not in ``pdf``).
    """
    s, jammed = _sizes_of(s, jammed)
    bins_per_decade = as_count(bins_per_decade, "bins_per_decade", minimum=1)
    jams = int(jammed.sum())
    if jams == 0:
        raise ValueError("log_binned_pdf needs at least one jammed avalanche (every one ran out)")
    top = int(s.max())
    decades = int(np.ceil(np.log10(top + 1))) + 1
    edges = np.unique(np.floor(10.0 ** (np.arange(decades * bins_per_decade + 1) / bins_per_decade)).astype(np.int64))
    edges = np.concatenate([[0], edges[: int(np.searchsorted(edges, top, side="right")) + 1]])
    counts = np.histogram(s[jammed], bins=edges)[0]
    censored = np.histogram(s[~jammed], bins=edges)[0]
    width = np.diff(edges)
    lo, hi = edges[:-1], edges[1:] - 1
    return pd.DataFrame({
        "s_from": edges[:-1], "s_to": edges[1:], "width": width, "s_mid": np.sqrt(lo * hi.astype(float)),
        "count": counts, "pdf": counts / (jams * width), "pdf_err": np.sqrt(counts) / (jams * width),
        "ran_out": censored,
    })  # fmt: skip


def _lags(lags) -> list[int]:
    if isinstance(lags, numbers.Integral) and not isinstance(lags, bool):
        lags = (lags,)
    if not isinstance(lags, (list, tuple, np.ndarray)) or not len(lags):
        raise TypeError(f"lags must be a sequence of integers >= 1, got {type(lags).__name__}")
    return [as_count(lag, "lags", minimum=1) for lag in lags]


def _in_order(values, groups, name: str) -> tuple[np.ndarray, list[np.ndarray]]:
    """``values`` as finite floats and the row indices of each group, in the rows' order."""
    x = np.asarray(values)
    if x.ndim != 1:
        raise ValueError(f"{name} must be 1-D, got shape {x.shape}")
    if not len(x):
        raise ValueError(f"{name} is empty")
    if not (np.issubdtype(x.dtype, np.integer) or np.issubdtype(x.dtype, np.floating)) or x.dtype == bool:
        raise TypeError(f"{name} must be numbers, got dtype {x.dtype}")
    x = x.astype(np.float64)
    if not np.all(np.isfinite(x)):
        raise ValueError(f"{name} must be finite numbers")
    labels = _groups(groups, len(x))
    if labels is None:
        return x, [np.arange(len(x))]
    _, first, index = np.unique(labels, return_index=True, return_inverse=True)
    return x, [np.flatnonzero(index == k) for k in np.argsort(first)]


def lag_correlation(s, lags=(1, 2, 5), groups=None, block: int = 10) -> pd.DataFrame:
    """The autocorrelation of successive avalanches at each lag, within each sequence.

    ``r(L) = sum over sequences and t of (s_t - m) (s_{t+L} - m) / sum over sequences
    and t of (s_t - m)**2``, ``m`` the mean of each sequence, the pairs (t, t + L) taken
    inside a sequence only: two sequences are never paired, nor are their means mixed (a
    spread of means between silos would otherwise read as a positive correlation). It
    is the usual estimator of the autocorrelation function, pooled over the sequences;
    with each sequence's own mean removed it is low by about 1 / (its length) at no
    correlation.

    Parameters
    ----------
    s : array of numbers
        The avalanche sizes (or any value of each avalanche), each sequence in the order
        its avalanches happened.
    lags : sequence of int
        The lags (>= 1).
    groups : array, optional
        A label per avalanche, its sequence (default: one sequence).
    block : int
        Successive avalanches of a sequence per block of the error (>= 1).

    Returns
    -------
    pandas.DataFrame
        One row per lag: ``lag``, ``pairs`` (the pairs it is over), ``correlation``,
        ``correlation_err`` (the cluster-robust error of the ratio over blocks of
        ``block`` successive avalanches, a pair in the block of its first avalanche: it
        holds for correlated avalanches if the blocks are longer than the correlation),
        ``white_err`` (``1 / sqrt(pairs)``, the large-n error of r(L) when the avalanches
        are independent: the yardstick to read a correlation against zero). NaN where
        there is no pair or every size is its sequence's mean.
    """
    lags = _lags(lags)
    block = as_count(block, "block", minimum=1)
    x, members = _in_order(s, groups, "s")
    centred, labels, offset = [], [], 0
    for rows in members:
        v = x[rows]
        centred.append(v - v.mean())
        labels.append(offset + np.arange(len(v)) // block)
        offset += len(v) // block + 1
    out = []
    for lag in lags:
        num, den, pairs = [], [], 0
        for v in centred:
            products = np.zeros(len(v))
            if len(v) > lag:
                products[:-lag] = v[:-lag] * v[lag:]
                pairs += len(v) - lag
            num.append(products)
            den.append(v * v)
        num_all, den_all, lab = np.concatenate(num), np.concatenate(den), np.concatenate(labels)
        total = den_all.sum()
        r = float(num_all.sum() / total) if pairs and total > 0 else np.nan
        err = _cluster_ratio_err(num_all, den_all, lab) if np.isfinite(r) else np.nan
        out.append({"lag": lag, "pairs": pairs, "correlation": r, "correlation_err": err,
                    "white_err": 1.0 / np.sqrt(pairs) if pairs else np.nan})  # fmt: skip
    return pd.DataFrame(out, columns=["lag", "pairs", "correlation", "correlation_err", "white_err"])


def flow_rate(disks, duration, groups=None) -> tuple[pd.DataFrame, float, float]:
    """Disks out per unit of the model's time, per avalanche and over all of them.

    Parameters
    ----------
    disks : array of numbers
        The disks out in each avalanche's interval (>= 0).
    duration : array of numbers
        The interval's length in the model's time (sweeps × the discharge step δ, a disk
        falling δ a sweep; >= 0). An avalanche with no duration has no rate of its own
        (NaN) and adds nothing to the overall one.
    groups : array, optional
        A label per avalanche (its block of successive avalanches, its sequence).

    Returns
    -------
    (pandas.DataFrame, float, float)
        ``disks``, ``duration`` and ``rate`` (``disks / duration``) per avalanche; the
        overall rate ``sum(disks) / sum(duration)`` (what a clock on the outlet reads over
        the whole flowing time, a long avalanche weighing more than a short one); and its
        standard error, the cluster-robust error of the ratio over ``groups`` (over the
        avalanches without), NaN with fewer than two.
    """
    n, _ = _in_order(disks, None, "disks")
    t, _ = _in_order(duration, None, "duration")
    if t.shape != n.shape:
        raise ValueError(f"disks and duration must be of one length, got {len(n)} and {len(t)}")
    if np.any(n < 0):
        raise ValueError(f"disks must be >= 0, got {n.min()}")
    if np.any(t < 0):
        raise ValueError(f"duration must be >= 0, got {t.min()}")
    labels = _groups(groups, len(n))
    labels = np.arange(len(n)) if labels is None else labels
    with np.errstate(divide="ignore", invalid="ignore"):
        rate = np.where(t > 0, n / np.where(t > 0, t, 1.0), np.nan)
    used = t > 0
    total = t[used].sum()
    overall = float(n[used].sum() / total) if total > 0 else np.nan
    err = _cluster_ratio_err(n * used, t * used, labels) if total > 0 else np.nan
    return pd.DataFrame({"disks": n, "duration": t, "rate": rate}), overall, err


TAIL_MINIMUM = 10
"""The fewest avalanches of at least one disk :func:`tail_test` compares tails over."""


@dataclass(frozen=True)
class TailTest:
    """The comparison of a power-law and an exponential tail (:func:`tail_test`).

    Attributes
    ----------
    R : float
        The normalised log-likelihood ratio of the power law to the exponential over the
        tail (Vuong's statistic, the ratio over its standard deviation and sqrt(n_tail)):
        > 0 favours the power law, < 0 the exponential.
    p : float
        The probability of a ratio of that size or more by chance when both fit equally
        well: the sign of ``R`` is to be believed when ``p`` is small (Clauset et al.
        take p < 0.1), and neither is favoured otherwise.
    xmin : float
        The least s of the tail.
    alpha : float
        The power law's exponent, p(s) ∝ s^-alpha for s >= xmin.
    lambda_ : float
        The exponential's rate, p(s) ∝ exp(-lambda_ s) for s >= xmin.
    n_tail : int
        The avalanches in the tail (s >= xmin).
    n : int
        The avalanches the test saw (jammed, at least one disk).
    notes : tuple of str
        What the ``powerlaw`` package said of its fits (e.g. a parameter fitted at the
        edge of its range: the law fits badly, or the tail is too short to tell); empty
        when it said nothing.
    """

    R: float
    p: float
    xmin: float
    alpha: float
    lambda_: float
    n_tail: int
    n: int
    notes: tuple[str, ...] = ()

    def preferred(self, significance: float = 0.1) -> str:
        """``"power_law"`` or ``"exponential"`` when ``p < significance`` (the sign of
        ``R``), ``"neither"`` otherwise."""
        if not self.p < significance:
            return "neither"
        return "power_law" if self.R > 0 else "exponential"


def tail_test(s, xmin=None, jammed=None) -> TailTest:
    """Exponential or power-law tail: the likelihood-ratio test of Clauset, Shalizi &
    Newman (SIAM Review 51, 661, 2009), as the ``powerlaw`` package implements it
    (Alstott, Bullmore & Plenz, PLoS ONE 9, e85777, 2014).

    Both laws are fitted by maximum likelihood as discrete distributions over the tail
    s >= xmin, and ``R`` and ``p`` (:class:`TailTest`) say which fits better and whether
    that can be told. ``xmin`` not given is the package's: the one that makes the fitted
    power law closest to the data (Kolmogorov–Smirnov). Only the avalanches that jammed
    with at least one disk out enter: a power law has no s = 0, and an avalanche that ran
    out is cut by the silo (censored), a tail the test would read as shorter than it is
    (how many were left out is for the caller to say: :func:`log_binned_pdf` counts them).

    Parameters
    ----------
    s : array of int
        The avalanche sizes.
    xmin : number, optional
        The least s of the tail (>= 1); default: the package's choice.
    jammed : array of bool, optional
        Whether each avalanche jammed; default all.

    Returns
    -------
    TailTest

    Raises
    ------
    ImportError
        Without the ``powerlaw`` package (``pip install granjam[flows]``).
    ValueError
        With fewer than :data:`TAIL_MINIMUM` jammed avalanches of at least one disk (or
        in the tail), or all of one size.
    """
    s, jammed = _sizes_of(s, jammed)
    if xmin is not None:
        if isinstance(xmin, bool) or not isinstance(xmin, numbers.Real):
            raise TypeError(f"xmin must be a number >= 1 or None, got {type(xmin).__name__}")
        if not np.isfinite(xmin) or xmin < 1:
            raise ValueError(f"xmin must be a number >= 1, got {xmin}")
    try:
        import powerlaw
    except ImportError:
        raise ImportError(
            "granjam.stats.tail_test needs the powerlaw package: pip install 'granjam[flows]' (or pip install powerlaw)"
        ) from None
    x = s[jammed & (s >= 1)]
    if len(x) < TAIL_MINIMUM:
        raise ValueError(f"tail_test needs at least {TAIL_MINIMUM} jammed avalanches of s >= 1, got {len(x)}")
    if xmin is not None and np.sum(x >= xmin) < TAIL_MINIMUM:
        raise ValueError(
            f"tail_test needs at least {TAIL_MINIMUM} avalanches with s >= xmin = {xmin}, got {np.sum(x >= xmin)}"
        )
    if len(np.unique(x)) < 2:
        raise ValueError(f"tail_test needs avalanches of more than one size, got only s = {x[0]}")
    # powerlaw 2.0 warns about its own use of a deprecated attribute of its own, its
    # likelihoods take logs of zeros at the tail's edge, and its fits start scipy's
    # optimiser from a guess outside its own bounds (which scipy moves inside): warnings
    # about the package, not about the data, which would otherwise fail every caller that
    # makes warnings errors. What it says of the fit itself (a parameter at the edge of
    # its range) is kept in ``notes``, but for one false alarm: it flags every fitted
    # parameter within an absolute 0.01 of its bound, so every exponential of λ < 0.01
    # (a tail of mean above 100 disks, the avalanches of a wide outlet; its own source
    # says as much in a TODO); the flag is kept where λ < 1e-4, a mean beyond any silo.
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        fit = powerlaw.Fit(x.astype(np.float64), discrete=True, xmin=None if xmin is None else float(xmin), verbose=0)
        R, p = fit.distribution_compare("power_law", "exponential", normalized_ratio=True)
        alpha, rate = float(fit.power_law.alpha), float(fit.exponential.Lambda)
    notes = []
    for w in caught:
        text = str(w.message)
        if issubclass(w.category, (DeprecationWarning, RuntimeWarning)) or text.startswith("Initial guess is not"):
            continue
        if text.startswith("Fitted parameters are very close to the edge") and text.endswith(
            "distribution exponential; consider changing these ranges."
        ):
            if rate >= 1e-4:
                continue
        if text not in notes:
            notes.append(text)
    tail = int(np.sum(x >= fit.xmin))
    return TailTest(
        R=float(R), p=float(p), xmin=float(fit.xmin), alpha=alpha, lambda_=rate, n_tail=tail, n=len(x),
        notes=tuple(notes),
    )  # fmt: skip

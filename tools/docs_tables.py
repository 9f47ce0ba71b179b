"""The tables of the docs pages (docs/reference/*.md, docs/notebook/*.md) that come from
data under docs/data, generated in place.

Usage:
    python tools/docs_tables.py            # rewrite every marked block of the pages
    python tools/docs_tables.py --check    # exit 1, listing the stale blocks, if any differs

A generated table sits between two marker lines (indented like the table, if it is
inside a list item):

    <!-- table:NAME -->
    | ... |
    <!-- /table:NAME -->

NAME is one of the functions registered below with ``@table``; each reads only files
under docs/data. A table whose numbers are in no committed data file (benchmark
timings, throwaway runs) is written by hand and preceded by a line
``<!-- hand-written: where it was measured -->`` (``tests/test_docs.py`` checks both).

Standard errors. Where the per-packing rows are committed (the study's discharges, the
trade study's and the kernel comparison's packings), errors are standard errors of means
of blocks of 10 successive packings of each chain, as ``lab/trade_study.py`` and
``lab/kernel_equivalence.py`` compute them (``granjam.block_sem``, re-implemented
here so that this script needs only numpy and pandas, not the compiled extension).
Where only a summary is committed (φ and arches of ``granjam reproduce``, the
sensitivity runs), the file's own error is quoted, which is the naive standard error
of the saved packings taken as independent, and the page says so.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
DATA = DOCS / "data"
# The folders of pages: the reference (what the code does) and the notebook (what was measured).
PAGE_DIRS = [DOCS / "reference", DOCS / "notebook"]
BLOCK = 10

OPEN = re.compile(r"^(?P<indent>[ \t]*)<!-- table:(?P<name>[\w.-]+) -->[ \t]*$")
CLOSE = re.compile(r"^(?P<indent>[ \t]*)<!-- /table:(?P<name>[\w.-]+) -->[ \t]*$")
ANY_MARKER = re.compile(r"<!--\s*/?\s*table\b")

TABLES: dict[str, Callable[[], str]] = {}


def table(fn: Callable[[], str]) -> Callable[[], str]:
    TABLES[fn.__name__] = fn
    return fn


# ---------------------------------------------------------------- statistics


def block_means(frame: pd.DataFrame, column: str, block: int = BLOCK) -> np.ndarray:
    """Means of ``column`` over runs of ``block`` successive rows (by ``tap``) of each
    ``replica``; an incomplete last run is dropped (``granjam.block_means``)."""
    means = []
    for _, chain in frame.sort_values(["replica", "tap"]).groupby("replica"):
        v = chain[column].to_numpy(dtype=float)
        for k in range(len(v) // block):
            chunk = v[k * block : (k + 1) * block]
            chunk = chunk[~np.isnan(chunk)]
            if len(chunk):
                means.append(chunk.mean())
    return np.array(means)


def block_sem(frame: pd.DataFrame, column: str, block: int = BLOCK) -> float:
    """Standard error of the mean from :func:`block_means` (``granjam.block_sem``)."""
    means = block_means(frame, column, block)
    return float(means.std(ddof=1) / np.sqrt(len(means))) if len(means) > 1 else float("nan")


# ---------------------------------------------------------------- formatting


def minus(text: str) -> str:
    return text.replace("-", "−")


def gam(g: float) -> str:
    """Γ as the pages write it: 0.173, 1.0, 1.414."""
    text = f"{g:g}"
    return text if "." in text or "e" in text else text + ".0"


def pm(value: float, error: float, decimals: int) -> str:
    return f"{value:.{decimals}f} ± {error:.{decimals}f}"


def pm2(value: float, error: float) -> str:
    """value ± error with two significant digits in the error."""
    decimals = max(0, 1 - math.floor(math.log10(abs(error)))) if error > 0 else 4
    return pm(value, error, decimals)


def signed(x: float, decimals: int) -> str:
    return minus(f"{x:+.{decimals}f}")


def p_value(p: float) -> str:
    if p < 0.001:
        mantissa, exponent = f"{p:.0e}".split("e")
        return f"{mantissa}e-{int(exponent[1:])}"
    return f"{p:.2g}"


def markdown(header: list[str], rows: list[list[str]]) -> str:
    for row in rows:
        assert len(row) == len(header), (header, row)
        assert all(cell.strip() and cell.strip().lower() != "nan" for cell in row), row
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines)


def read(relative: str) -> pd.DataFrame:
    return pd.read_csv(DATA / relative)


# ---------------------------------------------------------------- docs/notebook/scenes.md


def _load_stats():
    """granjam's discharge statistics (python/granjam/stats.py needs only numpy and pandas),
    loaded from its file so that this script runs without the compiled extension."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("granjam_stats", ROOT / "python" / "granjam" / "stats.py")
    module = importlib.util.module_from_spec(spec)
    # Registered before it runs: its dataclasses (TailTest) look their module up by name.
    sys.modules.setdefault(spec.name, module)
    spec.loader.exec_module(module)
    return module


stats = _load_stats()
OBSTACLE_BLOCK = 15  # lab/obstacle_study.py's BLOCK: packings per block of a chain
HAZARD_SPLIT = 30  # disks out: the obstacle's hazard is the box's before, and falls after


def _blocks(frame: pd.DataFrame, block: int) -> np.ndarray:
    """A label per row: its block of ``block`` successive rows (by tap) of its chain."""
    frame = frame.sort_values(["replica", "tap"])
    rank = frame.groupby("replica").cumcount().to_numpy()
    return frame["replica"].to_numpy() * 100_000 + rank // block


def mean_with_chains(frame: pd.DataFrame, block: int) -> tuple[float, float, list[float], bool]:
    """⟨s⟩ with the larger of its block error and its between-chain error (the spread of the
    chains' means over the square root of their number), the chains' means, and whether
    the chains disagree (the between-chain error is the larger)."""
    chains = frame.groupby("replica")["s"].mean()
    within = block_sem(frame, "s", block)
    between = chains.std(ddof=1) / np.sqrt(len(chains)) if len(chains) > 1 else np.nan
    err = np.nanmax([within, between])
    return float(frame["s"].mean()), float(err), chains.tolist(), bool(between > within)


def split_edges(frame: pd.DataFrame) -> list[int]:
    """Two bins of k, disks already out: before HAZARD_SPLIT and from it to the largest s."""
    return [0, HAZARD_SPLIT, max(HAZARD_SPLIT, int(frame["s"].max())) + 1]


def hazard_cells(frame: pd.DataFrame, block: int, edges: list[int]) -> pd.DataFrame:
    """The hazard in the bins ``edges`` with the larger of the errors over blocks and over chains."""
    frame = frame.sort_values(["replica", "tap"])
    s, jammed = frame["s"].to_numpy(), frame["jammed"].to_numpy(dtype=bool)
    by_block = stats.hazard(s, jammed, edges, groups=_blocks(frame, block))
    by_chain = stats.hazard(s, jammed, edges, groups=frame["replica"].to_numpy())
    by_block["hazard_err"] = np.fmax(by_block["hazard_err"], by_chain["hazard_err"])
    return by_block


def per_1000(row: pd.Series, jams: bool = False) -> str:
    if not row["trials"]:
        return "–"
    text = pm2(1000 * row["hazard"], 1000 * row["hazard_err"]) if row["jams"] else f"0 (of {int(row['trials'])})"
    return text + (f" ({int(row['jams'])})" if jams and row["jams"] else "")


@table
def obstacle_mean_s() -> str:
    """⟨s⟩ and the hazard against the obstacle's gap, recomputed from every discharge
    (docs/data/obstacle/discharges.csv.gz, lab/obstacle_study.py): the median, ⟨s⟩ with the
    larger of its block error (15 successive packings per chain) and its between-chain
    error, the ratio to the scene without an obstacle, and the jam probability per disk
    out (granjam.stats.hazard) before and after 30 disks out."""
    return _obstacle_mean_s(DATA / "obstacle" / "discharges.csv.gz")


@table
def obstacle_ordered_mean_s() -> str:
    """The same for the ordered part at the paper's 1000 equilibration taps
    (docs/data/obstacle/ordered/discharges.csv.gz, ``lab/obstacle_study.py run --ordered``)."""
    return _obstacle_mean_s(DATA / "obstacle" / "ordered" / "discharges.csv.gz")


@table
def obstacle_silo_size() -> str:
    """The box and g = 8 at Γ = 1.0 in silos of N = 1500 (docs/data/obstacle) and of other
    sizes (docs/data/obstacle/n<N>, ``lab/obstacle_study.py run --n N``)."""
    rows = []
    frames = []
    sizes = [(1500, DATA / "obstacle" / "discharges.csv.gz")]
    sizes += [(int(p.name[1:]), p / "discharges.csv.gz") for p in (DATA / "obstacle").glob("n[0-9]*") if p.is_dir()]
    for n, path in sizes:
        if path.exists():
            t = pd.read_csv(path)
            t = t[(t["gamma"] == 1.0) & (t["gap"].isna() | (t["gap"] == 8.0))]
            frames.append(t.assign(n=n))
    t = pd.concat(frames, ignore_index=True)
    t["gap"] = t["gap"].fillna(-1.0)
    for (d, n), at in t.groupby(["D", "n"], sort=True):
        ref = at[at["gap"] < 0]
        ref_mean, ref_err, _, _ = mean_with_chains(ref, OBSTACLE_BLOCK)
        for gap, g in at.groupby("gap"):
            mean, err, _, _ = mean_with_chains(g, OBSTACLE_BLOCK)
            h = hazard_cells(g, OBSTACLE_BLOCK, split_edges(g))
            cens, cens_err = stats.censored_mean(g["s"], g["jammed"].astype(bool), groups=_blocks(g, OBSTACLE_BLOCK))
            q = mean / ref_mean
            rows.append(
                [
                    f"{d:g}",
                    f"{n}",
                    "no obstacle" if gap < 0 else f"{gap:g}",
                    f"{len(g)}",
                    f"{g['s'].median():g}",
                    pm(mean, err, 1),
                    "1" if gap < 0 else f"{q:.2f} ± {q * np.hypot(err / mean, ref_err / ref_mean):.2f}",
                    per_1000(h.iloc[0]),
                    per_1000(h.iloc[1], jams=True),
                    f"{int((g['s'] > 300).sum())}",
                    f"{int(g['s'].max())}",
                    f"{len(g) - int(g['jammed'].sum())}",
                ]
            )
    return markdown(
        [
            "D",
            "N",
            "gap g",
            "discharges",
            "median s",
            "⟨s⟩",
            "⟨s⟩ / ⟨s⟩ without",
            f"jams per 1000 disks, k < {HAZARD_SPLIT}",
            f"jams per 1000 disks, k ≥ {HAZARD_SPLIT} (jams)",
            "s > 300",
            "largest s",
            "ran out",
        ],
        rows,
    )


def _obstacle_mean_s(path: Path) -> str:
    t = pd.read_csv(path)
    t["gap"] = t["gap"].fillna(-1.0)
    rows = []
    for (gamma, d), at in t.groupby(["gamma", "D"]):
        ref = at[at["gap"] < 0]
        ref_mean, ref_err, _, _ = mean_with_chains(ref, OBSTACLE_BLOCK)
        for gap, g in at.groupby("gap"):
            mean, err, chains, disagree = mean_with_chains(g, OBSTACLE_BLOCK)
            if gap < 0:
                ratio = "1"
            else:
                q = mean / ref_mean
                ratio = f"{q:.2f} ± {q * np.hypot(err / mean, ref_err / ref_mean):.2f}"
            h = hazard_cells(g, OBSTACLE_BLOCK, split_edges(g))
            rows.append(
                [
                    gam(gamma),
                    f"{d:g}",
                    "no obstacle" if gap < 0 else f"{gap:g}",
                    f"{len(g)}",
                    f"{g['s'].median():g}",
                    pm(mean, err, 1) + (" *" if disagree else ""),
                    " / ".join(f"{c:.1f}" for c in chains),
                    ratio,
                    per_1000(h.iloc[0]),
                    per_1000(h.iloc[1], jams=True),
                    f"{int((g['s'] > 300).sum())}",
                    f"{len(g) - int(g['jammed'].sum())}",
                ]
            )
    return markdown(
        [
            "Γ",
            "D",
            "gap g",
            "discharges",
            "median s",
            "⟨s⟩",
            "chains' ⟨s⟩",
            "⟨s⟩ / ⟨s⟩ without",
            f"jams per 1000 disks, k < {HAZARD_SPLIT}",
            f"jams per 1000 disks, k ≥ {HAZARD_SPLIT} (jams)",
            "s > 300",
            "ran out",
        ],
        rows,
    )


_HOPPERS = ("flat", "30", "45", "60", "75", "30,60", "75,90")  # lab/hopper_study.py's HOPPERS


def _hopper_label(hopper: str) -> str:
    if hopper == "flat":
        return "flat silo"
    left, _, right = hopper.partition(",")
    return f"{left}°" if not right else f"({left}°, {right}°)"


HOPPER_BLOCK = 10  # lab/hopper_study.py's BLOCK


@table
def hopper_jamming() -> str:
    """J (the fraction of discharges that jammed before the N = 700 disks ran out), ⟨s⟩ of
    the cut sizes, the censored mean and the Kaplan–Meier median (the discharges that
    emptied the hopper censored, granjam.stats) and the hazard, per hopper and opening,
    recomputed from every discharge (docs/data/hopper/discharges.csv.gz, lab/hopper_study.py);
    errors the larger of the block error (10 successive packings per chain) and the
    between-chain error."""
    t = pd.read_csv(DATA / "hopper" / "discharges.csv.gz", dtype={"hopper": str})
    t["jammed_f"] = t["jammed"].astype(float)
    rows = []
    for hopper in [h for h in _HOPPERS if h in set(t["hopper"])]:
        for d, g in t[t["hopper"] == hopper].groupby("D"):
            jams = int(g["jammed"].sum())
            jammed = g["jammed"].to_numpy(dtype=bool)
            j_chain = g.groupby("replica")["jammed_f"].mean()
            j_err = np.nanmax([block_sem(g, "jammed_f", HOPPER_BLOCK), j_chain.std(ddof=1) / np.sqrt(len(j_chain))])
            cens, cens_err = stats.censored_mean(g["s"], jammed, groups=_blocks(g, HOPPER_BLOCK))
            _, s_err, _, _ = mean_with_chains(g, HOPPER_BLOCK)
            median = stats.kaplan_meier_median(g["s"], jammed)
            h = hazard_cells(g, HOPPER_BLOCK, split_edges(g))
            rows.append(
                [
                    _hopper_label(hopper),
                    f"{d:g}",
                    f"{len(g)}",
                    pm(g["jammed_f"].mean(), j_err, 3) if jams < len(g) else "1",
                    pm(g["s"].mean(), s_err, 1),
                    pm2(cens, cens_err) if jams else "no jam",
                    f"{median:g}" if np.isfinite(median) else f"> {int(g['s'].max())}",
                    per_1000(h.iloc[0]),
                    per_1000(h.iloc[1], jams=True),
                    f"{int(g['s'].max())}",
                    f"{g.loc[g['jammed'], 'k'].mean():.2f}" if jams else "–",
                ]
            )
    return markdown(
        [
            "hopper",
            "D",
            "discharges",
            "J",
            "⟨s⟩ (cut by N)",
            "censored mean",
            "Kaplan–Meier median",
            f"jams per 1000 disks, k < {HAZARD_SPLIT}",
            f"jams per 1000 disks, k ≥ {HAZARD_SPLIT} (jams)",
            "largest s",
            "⟨k⟩ blocking",
        ],
        rows,
    )


@table
def obstacle_arches() -> str:
    """Where the blocking arch stands (docs/data/obstacle/arches.csv: the first 40
    discharges per gap, Γ and D, replayed exactly by lab/obstacle_study.py), jams only."""
    t = pd.read_csv(DATA / "obstacle" / "arches.csv")
    t["gap"] = t["gap"].fillna(-1.0)
    rows = []
    for (gamma, d, gap), g in t.groupby(["gamma", "D", "gap"]):
        where = " / ".join(f"{100 * (g['where'] == w).mean():.0f}" for w in ("under", "beside", "over"))
        rows.append(
            [
                gam(gamma),
                f"{d:g}",
                "no obstacle" if gap < 0 else f"{gap:g}",
                f"{len(g)}",
                f"{g['k'].mean():.1f}",
                "–" if gap < 0 else f"{100 * g['on_obstacle'].mean():.0f} %",
                "–" if gap < 0 else where,
                f"{g['y_mean'].mean():.2f}",
            ]
        )
    return markdown(
        [
            "Γ",
            "D",
            "gap g",
            "jams replayed",
            "⟨k⟩",
            "arch rests on the obstacle",
            "under / beside / over the obstacle (%)",
            "arch's mean height (diameters)",
        ],
        rows,
    )


# ---------------------------------------------------------------- docs/notebook/comparison.md


def _study_phi(study: str) -> str:
    phi = read(f"{study}/phi.csv").sort_values("gamma")
    paper = read(f"{study}/avalanches.csv").groupby("gamma")["phi_paper"].first()
    rows = []
    for _, r in phi.iterrows():
        pp = paper.get(r["gamma"], float("nan"))
        rows.append(
            [
                gam(r["gamma"]),
                pm(r["phi"], r["phi_sem"], 4),
                "–" if pp != pp else f"{pp:.4f}",
                pm(r["arches_per_particle"], r["arches_per_particle_sem"], 4),
                pm(r["mean_arch_size"], r["mean_arch_size_sem"], 3),
                str(int(r["packings"])),
                f"{r['seconds_per_tap']:.2f}",
            ]
        )
    return markdown(
        [
            "Γ",
            "φ granjam",
            "φ paper",
            "arches per particle",
            "mean arch size",
            "packings",
            "wall s per tap (2 replicas, 2 threads)",
        ],
        rows,
    )


def _study_s(study: str) -> str:
    """⟨s⟩ with block errors from the discharges (one per saved packing and D)."""
    av = read(f"{study}/avalanches.csv")
    discharges = pd.concat([pd.read_csv(f) for f in sorted((DATA / study).glob("gamma_*/discharges.csv"))])
    ds = sorted(av["D"].unique())
    rows = []
    for g, grp in av.sort_values("gamma").groupby("gamma"):
        cells = [gam(g)]
        for d in ds:
            r = grp[grp["D"] == d].iloc[0]
            mine = discharges[(np.isclose(discharges["gamma"], g)) & (np.isclose(discharges["D"], d))]
            assert len(mine) == r["discharges"] and np.isclose(mine["s"].mean(), r["s_mean"]), (study, g, d)
            sp = r["s_paper"]
            cells.append(pm(r["s_mean"], block_sem(mine, "s"), 1) + ("" if sp != sp else f" ({sp:g})"))
        cells.append(str(int(grp["discharges"].iloc[0])))
        rows.append(cells)
    return markdown(["Γ", *[f"⟨s⟩ D = {d:g} (paper)" for d in ds], "discharges per D"], rows)


@table
def study_phi() -> str:
    return _study_phi("study")


@table
def study_s() -> str:
    return _study_s("study")


def _paper_run() -> tuple[pd.DataFrame, pd.DataFrame, pd.DataFrame, int]:
    """The full-protocol study (docs/data/paper_natural): its packings, discharges, the
    paper's Table 1 merged into the report's ⟨s⟩, and the block (ten per chain)."""
    folder = DATA / "paper_natural"
    packings = pd.read_parquet(folder / "packings_summary.parquet")
    discharges = pd.read_parquet(folder / "discharges.parquet")
    avalanches = pd.read_csv(folder / "avalanches.csv")
    spec = json.loads((folder / "study.json").read_text())["spec"]
    block = max(1, spec["production_taps"] // spec["save_every"] // 10)
    return packings, discharges, avalanches, block


@table
def paper_natural_phi() -> str:
    """φ and arches of the full protocol, block errors over the saved packings."""
    packings, _, avalanches, block = _paper_run()
    phi = read("paper_natural/phi.csv")
    paper = avalanches.groupby("gamma")["phi_paper"].first()
    rows = []
    for g, grp in packings.groupby("gamma"):
        r = phi[np.isclose(phi["gamma"], g)].iloc[0]
        assert len(grp) == r["packings"]
        pp = paper.get(g, float("nan"))
        sem = block_sem(grp, "phi", block)
        rows.append(
            [
                gam(g),
                pm2(r["phi"], sem),
                "–" if pp != pp else f"{pp:.4f}",
                "–" if pp != pp else signed(r["phi"] - pp, 4),
                pm(r["arches_per_particle"], block_sem(grp, "arches_per_particle", block), 4),
                pm(r["mean_arch_size"], block_sem(grp, "mean_arch_size", block), 3),
            ]
        )
    return markdown(["Γ", "φ granjam", "φ paper", "granjam − paper", "arches per particle", "mean arch size"], rows)


@table
def paper_natural_s() -> str:
    """⟨s⟩ of the full protocol with block errors, the paper's value and the z-score."""
    _, discharges, avalanches, block = _paper_run()
    ds = sorted(avalanches["D"].unique())
    rows = []
    for g, grp in avalanches.sort_values("gamma").groupby("gamma"):
        cells = [gam(g)]
        for d in ds:
            r = grp[np.isclose(grp["D"], d)].iloc[0]
            mine = discharges[np.isclose(discharges["gamma"], g) & np.isclose(discharges["D"], d)]
            assert len(mine) == r["discharges"] and np.isclose(mine["s"].mean(), r["s_mean"]), (g, d)
            sem = block_sem(mine, "s", block)
            sp = r["s_paper"]
            z = (r["s_mean"] - sp) / sem
            cells.append(f"{pm(r['s_mean'], sem, 1)} ({sp:g}; z = {minus(f'{z:.0f}')})")
        rows.append(cells)
    return markdown(["Γ", *[f"⟨s⟩ D = {d:g} (paper; z)" for d in ds]], rows)


@table
def study_long_phi() -> str:
    return _study_phi("study_long")


@table
def study_long_s() -> str:
    return _study_s("study_long")


@table
def study_p_arch() -> str:
    pa = read("study/p_arch.csv").pivot(index="gamma", columns="D", values="p_arch").sort_index()
    rows = [[gam(g)] + [f"{v:.4f}" for v in r.values] for g, r in pa.iterrows()]
    return markdown(["Γ", *[f"P_arch({d:g})" for d in pa.columns]], rows)


@table
def sensitivity() -> str:
    a = read("sensitivity_0.447.csv").set_index("variant")
    b = read("sensitivity_0.548.csv").set_index("variant")
    variants = list(a.index) + [v for v in b.index if v not in a.index]

    def cell(frame: pd.DataFrame, variant: str, fmt: Callable[[pd.Series], str]) -> str:
        return fmt(frame.loc[variant]) if variant in frame.index else "–"

    rows = []
    for v in variants:
        rows.append(
            [
                v,
                cell(a, v, lambda r: pm(r["phi"], r["phi_sem"], 4)),
                cell(b, v, lambda r: pm(r["phi"], r["phi_sem"], 4)),
                cell(a, v, lambda r: f"{r['arches_per_particle']:.3f}")
                + " / "
                + cell(b, v, lambda r: f"{r['arches_per_particle']:.3f}"),
                cell(a, v, lambda r: f"{r['mean_arch_size']:.2f}")
                + " / "
                + cell(b, v, lambda r: f"{r['mean_arch_size']:.2f}"),
                *[cell(b, v, lambda r, d=d: pm(r[f"s_D{d}"], r[f"s_D{d}_sem"], 1)) for d in ("2", "2.5", "2.75")],
            ]
        )
    return markdown(
        [
            "variant",
            "φ at Γ = 0.447",
            "φ at Γ = 0.548",
            "arches per particle (0.447 / 0.548)",
            "mean arch size (0.447 / 0.548)",
            "⟨s⟩ D = 2.0 (Γ = 0.548)",
            "⟨s⟩ D = 2.5 (Γ = 0.548)",
            "⟨s⟩ D = 2.75 (Γ = 0.548)",
        ],
        rows,
    )


# ---------------------------------------------------------------- docs/notebook/performance.md


def _gamma_of(path: Path) -> float:
    return float(re.search(r"gamma_([0-9.]+?)\.csv$", path.name).group(1))


@table
def trade_discharge_delta() -> str:
    rows = []
    for path in sorted((DATA / "trade").glob("discharge_delta_gamma_*.csv"), key=_gamma_of):
        t = pd.read_csv(path)
        deltas = sorted((c[2:] for c in t.columns if c.startswith("s_")), key=float)
        ref = "0.0062"
        for d in [ref] + [d for d in deltas if d != ref]:
            if d == ref:
                diff = "(reference)"
            else:
                t["_d"] = t[f"s_{d}"] - t[f"s_{ref}"]
                diff = minus(f"{t['_d'].mean():+.1f} ± {block_sem(t, '_d'):.1f}")
            rows.append(
                [gam(_gamma_of(path)), d, f"{t[f's_{d}'].mean():.1f}", diff, f"{t[f'core_seconds_{d}'].iloc[0]:.3f}"]
            )
    return markdown(
        ["Γ", "discharge δ", "⟨s⟩ at D = 2.5", "paired difference from δ = 0.0062", "core-s per discharge (loaded)"],
        rows,
    )


def _equivalence(folder: str, ks: bool) -> str:
    c = read(f"{folder}/comparison.csv")
    labels = {
        "phi": "φ",
        "arches_per_particle": "arches per particle",
        "mean_arch_size": "mean arch size",
        "s": "⟨s⟩ at D = 2.5",
    }
    rows = []
    for _, r in c.iterrows():
        row = [
            gam(r["gamma"]),
            labels[r["measure"]],
            pm2(r["plain"], r["plain_sem"]),
            pm2(r["fast"], r["fast_sem"]),
            signed(r["diff_in_sem"], 1),
            f"{r['welch_p']:.2f}",
        ]
        rows.append(row + ([p_value(r["ks_p"])] if ks else []))
    header = ["Γ", "measure", "plain", "fast", "difference / σ", "Welch p"] + (["KS p"] if ks else [])
    return markdown(header, rows)


@table
def equivalence() -> str:
    return _equivalence("equivalence", ks=True)


@table
def equivalence_chains() -> str:
    return _equivalence("equivalence_chains", ks=False)


@table
def equivalence_discharge() -> str:
    rows = []
    for path in sorted((DATA / "equivalence").glob("discharge_pairs_gamma_*.csv"), key=_gamma_of):
        t = pd.read_csv(path)
        t["_d"] = t["s_fast"] - t["s_plain"]
        rows.append(
            [
                gam(_gamma_of(path)),
                str(len(t)),
                f"{t['s_plain'].mean():.1f}",
                f"{t['s_fast'].mean():.1f}",
                minus(f"{t['_d'].mean():+.1f} ± {block_sem(t, '_d'):.1f}"),
                f"{t['seconds_plain'].iloc[0]:.2f}",
                f"{t['seconds_fast'].iloc[0]:.2f}",
            ]
        )
    return markdown(
        [
            "Γ",
            "packings",
            "⟨s⟩ plain",
            "⟨s⟩ fast",
            "paired difference (fast − plain)",
            "core-s per discharge, plain (loaded)",
            "fast (loaded)",
        ],
        rows,
    )


def _trade_scan_rows(t: pd.DataFrame, key: str) -> list[list[str]]:
    rows = []
    for _, r in t.iterrows():
        rows.append(
            [
                gam(r["gamma"]),
                f"{r[key]:g}",
                pm(r["phi"], r["phi_sem"], 4),
                pm(r["arches_per_particle"], r["arches_per_particle_sem"], 4),
                pm(r["mean_arch_size"], r["mean_arch_size_sem"], 3),
                pm(r["s"], r["s_sem"], 1),
            ]
        )
    return rows


@table
def trade_delta() -> str:
    t = read("trade/delta.csv").merge(
        read("trade/cost.csv")[["gamma", "delta", "seconds_per_tap"]], on=["gamma", "delta"]
    )
    t = t.sort_values(["gamma", "delta"], ascending=[True, False])
    rows = _trade_scan_rows(t, "delta")
    for row, (_, r) in zip(rows, t.iterrows()):
        row += [f"{r['seconds_per_tap']:.3f}", f"{r['core_seconds_per_discharge'] / r['s']:.4f}"]
    return markdown(
        [
            "Γ",
            "δ",
            "φ",
            "arches per particle",
            "mean arch size",
            "⟨s⟩ at D = 2.5",
            "s per tap",
            "discharge s per disk out",
        ],
        rows,
    )


@table
def trade_loops() -> str:
    t = read("trade/loops.csv").sort_values(["gamma", "mc_loops"])
    rows = _trade_scan_rows(t, "mc_loops")
    for row, (_, r) in zip(rows, t.iterrows()):
        row.append(f"{r['core_seconds_per_tap']:.3f}")
    return markdown(
        [
            "Γ",
            "Monte Carlo loops",
            "φ",
            "arches per particle",
            "mean arch size",
            "⟨s⟩ at D = 2.5",
            "core-s per tap (loaded)",
        ],
        rows,
    )


@table
def trade_equilibration() -> str:
    t = read("trade/equilibration.csv")
    starts = [0, 10, 30, 100, 300]
    rows = []
    for g, x in t.groupby("gamma"):
        ref = x[(x["tap"] >= 501) & (x["tap"] <= 1000)]["phi"].mean()
        rows.append(
            [gam(g), f"{ref:.4f}"]
            + [signed(x[(x["tap"] >= e + 1) & (x["tap"] <= e + 100)]["phi"].mean() - ref, 4) for e in starts]
        )
    return markdown(["Γ", "φ over taps 501–1000", *[f"E = {e}" for e in starts]], rows)


# The accuracy levels of granjam.accuracy.ACCURACY_LEVELS, with what each is for; the
# numbers come from the trade study at Γ = 1.0 (and Γ = 0.447 for "standard").
LEVELS = [
    ("draft", 0.05, "exploring, disordered regime only (Γ ≳ 0.7)", "at Γ ≤ 0.45 the packings do not order"),
    ("standard", 0.02, "the disordered regime", "at Γ = 0.447 ordering is partly lost (φ {phi_0447})"),
    ("paper", 0.0062, "the default; the ordered regime", ""),
    ("fine", 0.003, "checking that a result does not depend on δ", ""),
]


@table
def accuracy_levels() -> str:
    delta = read("trade/delta.csv")
    ext = read("trade/delta_extrapolated.csv")
    cost = read("trade/cost.csv")

    def at(frame: pd.DataFrame, gamma: float, d: float) -> pd.Series:
        return frame[np.isclose(frame["gamma"], gamma) & np.isclose(frame["delta"], d)].iloc[0]

    zero = ext[np.isclose(ext["gamma"], 1.0)].set_index("measure")["at_delta_0"]
    paper_tap = at(cost, 1.0, 0.0062)["seconds_per_tap"]
    paper_disk = at(delta, 1.0, 0.0062)
    paper_disk = paper_disk["core_seconds_per_discharge"] / paper_disk["s"]
    rows = []
    for name, d, use, note in LEVELS:
        r = at(delta, 1.0, d)
        error = (
            f"φ {signed(r['phi'] - zero['phi'], 4)}, arches per particle "
            f"{signed(100 * (r['arches_per_particle'] / zero['arches_per_particle'] - 1), 1)} % at Γ = 1.0"
        )
        if note:
            r447 = at(delta, 0.447, d)
            error += "; " + note.format(phi_0447=pm(r447["phi"], r447["phi_sem"], 3))
        if d == 0.0062:
            ratio = "1"
        else:
            tap = at(cost, 1.0, d)["seconds_per_tap"] / paper_tap
            disk = r["core_seconds_per_discharge"] / r["s"] / paper_disk
            ratio = f"tap {tap:.1f}×, discharge about {disk:.1g}×"
        rows.append([f'`"{name}"`', f"{d:g}", use, error, ratio])
    return markdown(
        [
            "level",
            "δ",
            "for",
            "error against δ → 0 (measured)",
            'cost against "paper" at Γ = 1.0 (tap; discharge per disk out)',
        ],
        rows,
    )


@table
def delta_scan_plain() -> str:
    t = read("delta_scan_gamma1.csv").sort_values("delta", ascending=False)
    rows = [
        [
            f"{r['delta']:g}",
            str(int(r["packings"])),
            f"{r['phi']:.4f}",
            f"{r['arches_per_particle']:.4f}",
            f"{r['mean_arch_size']:.3f}",
            f"{r['s_D2_5']:.1f}",
            f"{r['seconds_per_tap']:.2f}",
        ]
        for _, r in t.iterrows()
    ]
    return markdown(
        ["δ", "packings", "φ", "arches per particle", "mean arch size", "⟨s⟩ at D = 2.5", "s per tap (loaded)"], rows
    )


# ---------------------------------------------------------------- the blocks


class MarkerError(ValueError):
    pass


def blocks(text: str) -> list[tuple[str, str, int, int]]:
    """The marked blocks of ``text``: (name, indent, first content line, end line), as
    line indices, the content being lines[first:end]. Raises MarkerError on a marker
    that is malformed, unmatched, nested or repeated."""
    lines = text.split("\n")
    found: list[tuple[str, str, int, int]] = []
    current: tuple[str, str, int] | None = None
    for i, line in enumerate(lines):
        o, c = OPEN.match(line), CLOSE.match(line)
        if not o and not c:
            if ANY_MARKER.search(line):
                raise MarkerError(f"line {i + 1}: malformed table marker: {line.strip()}")
            continue
        if o:
            if current is not None:
                raise MarkerError(f"line {i + 1}: table:{o['name']} opens inside table:{current[0]}")
            current = (o["name"], o["indent"], i + 1)
        else:
            if current is None or c["name"] != current[0] or c["indent"] != current[1]:
                raise MarkerError(f"line {i + 1}: /table:{c['name']} closes no open table:{c['name']}")
            found.append((current[0], current[1], current[2], i))
            current = None
    if current is not None:
        raise MarkerError(f"table:{current[0]} (line {current[2]}) is never closed")
    names = [b[0] for b in found]
    repeated = {n for n in names if names.count(n) > 1}
    if repeated:
        raise MarkerError(f"repeated blocks: {sorted(repeated)}")
    return found


def pages() -> list[Path]:
    """Every page that may hold a generated table."""
    return sorted(page for folder in PAGE_DIRS for page in folder.glob("*.md"))


def render(text: str, cache: dict[str, str]) -> tuple[str, list[str]]:
    """``text`` with every block regenerated, and the names of the blocks that changed."""
    lines = text.split("\n")
    stale = []
    for name, indent, first, end in reversed(blocks(text)):
        if name not in TABLES:
            raise MarkerError(f"unknown table {name!r} (known: {', '.join(sorted(TABLES))})")
        if name not in cache:
            cache[name] = TABLES[name]()
        new = [indent + line if line else line for line in cache[name].split("\n")]
        if lines[first:end] != new:
            stale.append(name)
            lines[first:end] = new
    return "\n".join(lines), sorted(stale)


def run(check: bool) -> list[str]:
    """Regenerate (or, with ``check``, only compare) every block of the pages; returns
    the stale blocks as ``page: table:NAME``, and the registered tables no page holds."""
    cache: dict[str, str] = {}
    problems, placed = [], set()
    for page in pages():
        text = page.read_text(encoding="utf-8")
        placed |= {b[0] for b in blocks(text)}
        new, stale = render(text, cache)
        problems += [f"{page.relative_to(ROOT)}: table:{name}" for name in stale]
        if stale and not check:
            page.write_text(new, encoding="utf-8")
    problems += [f"table:{name} is placed on no page" for name in sorted(set(TABLES) - placed)]
    return problems


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--check", action="store_true", help="change nothing; exit 1 listing the stale blocks")
    args = ap.parse_args()
    try:
        problems = run(args.check)
    except MarkerError as e:
        print(f"docs_tables: {e}", file=sys.stderr)
        sys.exit(2)
    unplaced = [p for p in problems if p.endswith("placed on no page")]
    for p in problems:
        if p not in unplaced:
            print(("stale: " if args.check else "rewritten: ") + p)
    for p in unplaced:
        print(p, file=sys.stderr)
    if unplaced or (args.check and problems):
        sys.exit(1)


if __name__ == "__main__":
    main()

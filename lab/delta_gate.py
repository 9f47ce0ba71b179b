"""Issue 33, item 3's yardstick: the stepped (fast) kernel's statistics at δ = 0.0062, 0.003
and 0.0015 and their extrapolation δ → 0, against which a limit kernel is to be judged.

In the paper's box (W = 24.78, N = 1500, the flat silo) the fast kernel, with the model's
``delta`` and ``discharge_delta`` both set to δ, taps chains at each Γ and discharges every
saved packing through D = 2, 2.5 and 3 (``granjam.study.run_study``). Per (Γ, δ) the
report gives φ, arches per particle, the mean arch size, n(k) per particle (arches of k = 2,
3, 4, 5 and 6 or more disks per disk, counted in the saved packings), ⟨s⟩ at each D and the
hazard in the first 30 disks out (``granjam.stats.hazard``: jams per disk out while k < 30),
each with the larger of its block error (blocks of 10 successive packings of a chain) and
its between-chain error; then, per measure, a weighted linear fit in δ over the δ measured:
the intercept (the δ → 0 value) with its error, the χ² of the fit (one degree of freedom
with three δ: curvature beyond the errors shows as χ² ≫ 1), and the drift, the fitted value
at δ = 0.0062 minus the intercept, with its significance (slope / its error).

``--scene`` adds the other scenes of the issue, each as the project's study of it builds it
(SCENES, below): ``hopper`` (lab/hopper_study.py's 30° hopper, N = 700, one scene and study
per D, its packing measures per D), ``obstacle`` (lab/obstacle_study.py's circle of radius
1 at g = 3) and ``mix14`` (lab/bidisperse_study.py's ``Bidisperse(1.4)``); ``box``, the
default, is the paper's box as above.

A cell is one chain at one (scene, Γ, δ): its own study folder ``g<Γ>_d<δ>_c<chain>`` under
OUT (the box's; other scenes' are prefixed, ``hopper_g1_d0.003_c2``, a hopper's holding one
study per D), with its own seed (the same for every Γ and δ of a chain). ``run`` goes round
by round (chain 0 of every scene, Γ and δ, then chain 1, ...), so a run stopped at any time
leaves a balanced set of whole chains (``--until HH:MM`` starts no round the last one's time
says would end after then); a cell already done (``cell.json`` written after its studies
completed, with its CPU seconds) is skipped, and a cell cut off mid-way resumes
(``run_study`` is resumable). ``box:7`` starts the box's chains at 7 (new chains beside the
first run's 0-6).

    python lab/delta_gate.py run OUT [--chains 8] [--gammas 1.0 0.447] [--deltas 0.0062 0.003 0.0015]
        [--scene box hopper obstacle mix14] [--until 13:05]
    python lab/delta_gate.py report OUT [--scene hopper] [--data docs/data/delta_gate/hopper]
    python lab/delta_gate.py tables --data docs/data/delta_gate     # from the committed data alone

OUT is not committed (the packings). ``report`` collects one scene's cells and writes
``packings.csv.gz`` (with the arch counts ``nk2`` ... ``nk6plus``, ``disks`` and, for the
hopper, ``made_for_D``), ``discharges.csv.gz``, ``series.csv.gz`` (φ after every tap) and
``cells.csv`` (one row per chain: its CPU seconds) under ``--data`` (by default
docs/data/delta_gate for the box, docs/data/delta_gate/SCENE for the others; it refuses a
folder whose ``cells.csv`` lists cells OUT does not hold, such as the box's first run, whose
packings are gone), then, like ``tables``, ``measures.csv`` (per Γ and δ), ``gate.csv`` (the
extrapolation per Γ and measure), ``equilibration.csv`` (φ over windows of taps) and
``report.txt``. The box's first run (docs/data/delta_gate) predates n(k): its tables have
none.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

import granjam
from granjam import Bidisperse, Model, Protocol, Scene
from granjam.arch_analysis import arches
from granjam.stats import hazard
from granjam.study.runner import check_folder

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tools"))
sys.path.insert(0, str(Path(__file__).resolve().parent))
import hopper_study
import obstacle_study
from mdtable import markdown

WIDTH = 24.78
N = 1500
DELTAS = (0.0062, 0.003, 0.0015)
GAMMAS = (1.0, 0.447)
OPENINGS = (2.0, 2.5, 3.0)
# Taps before the first saved packing, per Γ. At Γ = 1.0 the steady state is reached in a
# few taps (docs/notebook/scenes.md). The ordered regime needs long equilibration: after
# the 200 taps of the step-length scan (docs/notebook/performance.md, lab/trade_study.py
# delta) a first chain per δ at Γ = 0.447 was still ordering (φ 0.798, 0.794 and 0.820 at
# δ = 0.0062, 0.003, 0.0015 over its next 80 taps, 2026-12-24), so the ordered Γ take the
# paper's 1000.
EQUILIBRATION = {1.0: 30, 0.447: 1000, 0.316: 1000}
# Saved packings per chain and the taps between them: at Γ = 1.0 successive packings are
# nearly independent; in the ordered regime every second one is kept (a tap there is cheap
# beside the three discharges of a saved packing).
PACKINGS = 40
SAVE_EVERY = {1.0: 1, 0.447: 2, 0.316: 2}
SEED = 33_000
BLOCK = 10  # packings per block of the block errors
HAZARD_SPLIT = 30  # the hazard is measured over the first HAZARD_SPLIT disks out
FIT_AT = 0.0062  # the drift is the fitted value here minus the intercept
EQUILIBRATION_WINDOWS = (0, 30, 100, 300, 600, 1000, 1100)  # taps: φ per window, whether chains settled


# The other scenes (issue 33, item 3), each as the project's own study of it defines it:
# - ``hopper``: lab/hopper_study.py's symmetric 30° hopper (``hopper_study.scene_of("30", D)``,
#   N = 700, To's number), the cheapest of its hoppers and one that jams in nearly every
#   discharge at D <= 3 (J = 1, 1, 0.995 at D = 2, 2.5, 3 there), so ⟨s⟩ is hardly cut by N.
#   Its walls start at the opening's edges, so each D is its own scene: a hopper cell is
#   three studies, one per D (subfolders ``D2``, ``D2.5``, ``D3``), its packings and their
#   measures per D.
# - ``obstacle``: lab/obstacle_study.py's circle of radius 1 over the opening, its lowest
#   point at g = 3 (``obstacle_study.scene_of(3.0)``, N = 1500), where the blocking arches
#   rest on the obstacle or beside it (docs/notebook/scenes.md) and a discharge is cheap
#   (⟨s⟩ 11 and 17 at D = 2.5, 3); the high obstacles (g = 8) run 6-20 times longer.
# - ``mix14``: lab/bidisperse_study.py's mixture, ``Bidisperse(1.4)`` in the paper's box,
#   N = 1500, openings in small diameters.
SCENES = ("box", "hopper", "obstacle", "mix14")
HOPPER = "30"
OBSTACLE_GAP = 3.0
MIX_RATIO = 1.4
SCENE_N = {"box": N, "hopper": hopper_study.N, "obstacle": obstacle_study.N, "mix14": N}
NK_SIZES = (2, 3, 4, 5)  # n(k) per particle for these k, and for k >= NK_TOP
NK_TOP = 6
NK_COLUMNS = tuple(f"nk{k}" for k in NK_SIZES) + (f"nk{NK_TOP}plus",)


def cell_name(gamma: float, delta: float, chain: int, scene: str = "box") -> str:
    """The box keeps the names of the first run (``g1_d0.0062_c0``); other scenes are prefixed."""
    base = f"g{gamma:g}_d{delta:g}_c{chain}"
    return base if scene == "box" else f"{scene}_{base}"


def spec_of(gamma: float, delta: float, chain: int) -> granjam.StudySpec:
    """The box's study of one cell (the first run's, unchanged)."""
    return scene_spec(Scene(WIDTH), N, None, OPENINGS, gamma, delta, SEED + chain)


def scene_spec(scene: Scene, n: int, sizes, openings, gamma: float, delta: float, seed: int) -> granjam.StudySpec:
    every = SAVE_EVERY.get(gamma, 2)
    protocol = Protocol(
        n=n,
        equilibration_taps=EQUILIBRATION.get(gamma, 1000),
        production_taps=PACKINGS * every,
        save_every=every,
        replicas=1,
        seed=seed,
    )
    if sizes is not None:
        protocol = protocol.replace(sizes=sizes)
    return granjam.StudySpec(
        model=Model(delta=delta, discharge_delta=delta, kernel="fast"),
        scene=scene,
        protocol=protocol,
        gammas=(gamma,),
        openings=tuple(openings),
        segment_taps=50,
        discharge_batch=20,
    )


def studies_of(scene: str, gamma: float, delta: float, chain: int) -> list[tuple[str, granjam.StudySpec, float]]:
    """The studies of one cell: (subfolder, "" for the cell's own folder; spec; the opening
    the scene was built for, NaN where the packings do not depend on it)."""
    if scene == "box":
        return [("", spec_of(gamma, delta, chain), np.nan)]
    if scene == "obstacle":
        spec = scene_spec(obstacle_study.scene_of(OBSTACLE_GAP), SCENE_N[scene], None, OPENINGS, gamma, delta,
                          SEED + chain)  # fmt: skip
        return [("", spec, np.nan)]
    if scene == "mix14":
        spec = scene_spec(Scene(WIDTH), SCENE_N[scene], Bidisperse(MIX_RATIO), OPENINGS, gamma, delta, SEED + chain)
        return [("", spec, np.nan)]
    if scene == "hopper":
        rows = []
        for j, d in enumerate(OPENINGS):
            shape = hopper_study.scene_of(HOPPER, d)
            # Another seed per D: the three are separate scenes of one chain.
            seed = SEED + 1000 * (j + 1) + chain
            rows.append((f"D{d:g}", scene_spec(shape, SCENE_N[scene], None, shape.openings, gamma, delta, seed), d))
        return rows
    raise ValueError(f"--scene: one of {', '.join(SCENES)}, got {scene!r}")


def parse_scene(word: str) -> tuple[str, int]:
    """``hopper`` → ("hopper", 0); ``box:7`` → ("box", 7): the scene and its first chain."""
    name, _, first = word.partition(":")
    if name not in SCENES:
        raise ValueError(f"--scene: one of {', '.join(SCENES)} (optionally :FIRST_CHAIN), got {word!r}")
    if first and not first.isdigit():
        raise ValueError(f"--scene {word}: the first chain after ':' is a whole number, got {first!r}")
    return name, int(first or 0)


def run_cell(out: Path, scene: str, gamma: float, delta: float, chain: int) -> float:
    """Run one cell (all its studies) unless done; its CPU seconds (0 when it was done)."""
    folder = out / cell_name(gamma, delta, chain, scene)
    studies = studies_of(scene, gamma, delta, chain)
    if (folder / "cell.json").exists():
        # A done cell is skipped only if it holds these studies: a changed protocol is refused
        # by name (run_study's own check, which the skip would otherwise bypass).
        for sub, spec, _ in studies:
            check_folder(folder / sub if sub else folder, spec)
        return 0.0
    cpu, wall = time.process_time(), time.time()
    subfolders = []
    for sub, spec, _ in studies:
        study = granjam.study.run_study(folder / sub if sub else folder, spec, threads=1, progress=False)
        if not study.complete:
            raise RuntimeError(f"{folder.name}/{sub}: run_study returned an incomplete study")
        subfolders.append(sub)
    cpu, wall = time.process_time() - cpu, time.time() - wall
    info = {"scene": scene, "gamma": gamma, "delta": delta, "chain": chain, "cpu_s": cpu, "wall_s": wall}
    info["studies"] = subfolders
    info["finished_utc"] = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
    (folder / "cell.json").write_text(json.dumps(info) + "\n")
    print(f"{folder.name}: {cpu:.0f} CPU-s, {wall:.0f} s", flush=True)
    return cpu


def seconds_until(hhmm: str) -> float:
    """Seconds from now to the next HH:MM UTC of today (negative when it has passed)."""
    hours, minutes = (int(w) for w in hhmm.split(":"))
    now = time.gmtime()
    return (hours * 3600 + minutes * 60) - (now.tm_hour * 3600 + now.tm_min * 60 + now.tm_sec)


def cmd_run(args: argparse.Namespace) -> None:
    """Round by round: chain r of every (scene, Γ, δ), then chain r + 1, ...; with
    ``--until HH:MM`` (UTC) a round is not started when the last round's wall time says it
    would end after then, so a stopped run leaves whole rounds."""
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    scenes = [parse_scene(w) for w in args.scene]
    last_round = 0.0
    for r in range(args.chains):
        if args.until and last_round > seconds_until(args.until):
            print(f"round {r} not started: the last took {last_round:.0f} s, {args.until} UTC is nearer", flush=True)
            return
        start = time.time()
        for scene, first in scenes:
            for gamma in args.gammas:
                for delta in args.deltas:
                    run_cell(out, scene, gamma, delta, first + r)
        last_round = time.time() - start


def arch_counts(packing: granjam.Packing) -> dict:
    """n(k) of one packing: its arches of k = 2 ... NK_TOP - 1 disks and of NK_TOP or more."""
    ks = arches(packing)["k"].to_numpy()
    counts = {f"nk{k}": int(np.sum(ks == k)) for k in NK_SIZES}
    counts[f"nk{NK_TOP}plus"] = int(np.sum(ks >= NK_TOP))
    return counts


def studies_in(marker: Path, info: dict) -> list[tuple[Path, float]]:
    """The study folders of a cell and the opening each scene was built for (NaN if none)."""
    subs = info.get("studies", [""])
    return [(marker.parent / sub if sub else marker.parent, float(sub[1:]) if sub else np.nan) for sub in subs]


def cmd_report(args: argparse.Namespace) -> None:
    out = Path(args.out)
    data = Path(args.data) if args.data else default_data(args.scene)
    data.mkdir(parents=True, exist_ok=True)
    packings, discharges, series, cells = [], [], [], []
    for marker in sorted(out.glob("*/cell.json")):
        info = json.loads(marker.read_text())
        if info.get("scene", "box") != args.scene:
            continue
        tag = {"gamma": info["gamma"], "delta": info["delta"], "chain": info["chain"]}
        n_packings = n_discharges = disks_out = 0
        for folder, made_for in studies_in(marker, info):
            study = granjam.load(folder)
            p = study.packings[["tap", "phi", "arches_per_particle", "mean_arch_size"]].assign(**tag)
            counts = pd.DataFrame([arch_counts(study.packing(i)) for i in range(len(p))], index=p.index)
            disks = [len(study.packing(i)) for i in range(len(p))] if len(p) else []
            p = pd.concat([p, counts], axis=1).assign(disks=disks, made_for_D=made_for)
            d = study.discharges[["D", "tap", "s", "jammed", "k", "moves"]].assign(**tag)
            packings.append(p)
            series.append(study.series[["tap", "phi"]].assign(**tag, made_for_D=made_for))
            discharges.append(d)
            n_packings, n_discharges, disks_out = (
                n_packings + len(p),
                n_discharges + len(d),
                disks_out + int(d["s"].sum()),
            )
        cells.append({**{k: v for k, v in info.items() if k != "studies"}, "packings": n_packings,
                      "discharges": n_discharges, "disks_out": disks_out})  # fmt: skip
    if not cells:
        raise SystemExit(f"{out}: no cell of scene {args.scene} done yet")
    new = pd.DataFrame(cells)
    if (data / "cells.csv").exists():
        # The committed box data holds cells whose packings are no longer on disk: a report
        # from other cells into its folder would silently replace them.
        old = pd.read_csv(data / "cells.csv")
        key = ["gamma", "delta", "chain"]
        lost = old.merge(new[key], on=key, how="left", indicator=True)
        lost = lost[lost["_merge"] == "left_only"]
        if len(lost):
            raise SystemExit(
                f"{data / 'cells.csv'}: {len(lost)} of its cells are not in {out} (e.g. Γ = {lost.iloc[0]['gamma']:g}, "
                f"δ = {lost.iloc[0]['delta']:g}, chain {int(lost.iloc[0]['chain'])}); a report there would drop them: "
                "give another --data"
            )
    pd.concat(packings, ignore_index=True).to_csv(data / "packings.csv.gz", index=False, float_format="%.7g")
    pd.concat(discharges, ignore_index=True).to_csv(data / "discharges.csv.gz", index=False, float_format="%.7g")
    pd.concat(series, ignore_index=True).to_csv(data / "series.csv.gz", index=False, float_format="%.7g")
    new.to_csv(data / "cells.csv", index=False, float_format="%.6g")
    args.data = str(data)
    cmd_tables(args)


def default_data(scene: str) -> Path:
    """The box's committed data is docs/data/delta_gate; another scene's, a folder in it."""
    root = Path("docs/data/delta_gate")
    return root if scene == "box" else root / scene


def blocks_of(table: pd.DataFrame) -> np.ndarray:
    """A label per row: its block of BLOCK successive packings of its chain."""
    table = table.reset_index(drop=True)
    rank = table.groupby("chain").cumcount().to_numpy()
    return table["chain"].to_numpy() * 100_000 + rank // BLOCK


def mean_and_error(table: pd.DataFrame, column: str) -> tuple[float, float]:
    """The mean of ``column`` and the larger of its block error (whole blocks of BLOCK
    successive rows per chain) and its between-chain error (NaN where neither exists)."""
    table = table.sort_values(["chain", "tap"]).reset_index(drop=True)
    full = table.groupby("chain")["tap"].transform("size") // BLOCK * BLOCK
    kept = table[table.groupby("chain").cumcount() < full]
    blocks = kept.groupby(blocks_of(kept))[column].mean()
    block_err = blocks.std(ddof=1) / np.sqrt(len(blocks)) if len(blocks) > 1 else np.nan
    chains = table.groupby("chain")[column].mean()
    between = chains.std(ddof=1) / np.sqrt(len(chains)) if len(chains) > 1 else np.nan
    errors = [e for e in (block_err, between) if np.isfinite(e)]
    return float(table[column].mean()), float(max(errors)) if errors else np.nan


def early_hazard(dis: pd.DataFrame) -> tuple[float, float]:
    """Jams per disk out over the first HAZARD_SPLIT disks, errors over blocks and chains."""
    dis = dis.sort_values(["chain", "tap"]).reset_index(drop=True)
    s, jammed = dis["s"].to_numpy(), dis["jammed"].to_numpy(dtype=bool)
    edges = [0, HAZARD_SPLIT, max(HAZARD_SPLIT, int(s.max())) + 1]
    by_block = hazard(s, jammed, edges, groups=blocks_of(dis))
    by_chain = hazard(s, jammed, edges, groups=dis["chain"].to_numpy())
    return float(by_block["hazard"].iloc[0]), float(max(by_block["hazard_err"].iloc[0], by_chain["hazard_err"].iloc[0]))


def packing_measures(packings: pd.DataFrame) -> pd.DataFrame:
    """The per-packing measures: φ, arches per particle, mean arch size and, where the
    packings carry their arch counts (not the box's first run), n(k) per particle."""
    table = packings.copy()
    columns = ["phi", "arches_per_particle", "mean_arch_size"]
    for column in NK_COLUMNS:
        if column in table and table[column].notna().any():
            table[f"{column}_pp"] = table[column] / table["disks"]
            columns.append(f"{column}_pp")
    return table, columns


def measures_of(packings: pd.DataFrame, discharges: pd.DataFrame) -> pd.DataFrame:
    """One row per (Γ, δ, measure): value, error, chains, samples. A scene built for one
    opening (the hopper) gives its packing measures per opening (``phi_D2``, ...)."""
    rows = []
    packings, columns = packing_measures(packings)
    if "made_for_D" not in packings:
        packings = packings.assign(made_for_D=np.nan)
    made_for = packings["made_for_D"].fillna(-1.0)
    for (gamma, delta, d_made), p in packings.groupby(["gamma", "delta", made_for]):
        tag = {"gamma": gamma, "delta": delta, "chains": p["chain"].nunique()}
        suffix = "" if d_made < 0 else f"_D{d_made:g}"
        for column in columns:
            if p[column].isna().all():
                continue
            value, err = mean_and_error(p, column)
            rows.append({**tag, "measure": column + suffix, "value": value, "err": err, "samples": len(p)})
    for (gamma, delta), p in packings.groupby(["gamma", "delta"]):
        tag = {"gamma": gamma, "delta": delta, "chains": p["chain"].nunique()}
        dis = discharges[(discharges["gamma"] == gamma) & (discharges["delta"] == delta)]
        for d, one in dis.groupby("D"):
            value, err = mean_and_error(one, "s")
            rows.append({**tag, "measure": f"s_D{d:g}", "value": value, "err": err, "samples": len(one)})
            value, err = early_hazard(one)
            rows.append(
                {**tag, "measure": f"hazard{HAZARD_SPLIT}_D{d:g}", "value": value, "err": err, "samples": len(one)}
            )
    # Per (Γ, δ): the packing measures, then the discharges' (the first run's order).
    return pd.DataFrame(rows).sort_values(["gamma", "delta"], kind="stable").reset_index(drop=True)


def weighted_line(x: np.ndarray, y: np.ndarray, err: np.ndarray) -> dict:
    """The weighted least-squares line y = a + b x: a, b, their errors, covariance and χ²."""
    w = 1.0 / err**2
    design = np.column_stack([np.ones_like(x), x])
    cov = np.linalg.inv(design.T @ (design * w[:, None]))
    a, b = cov @ (design.T @ (w * y))
    chi2 = float(np.sum(w * (y - a - b * x) ** 2))
    return {"a": a, "a_err": np.sqrt(cov[0, 0]), "b": b, "b_err": np.sqrt(cov[1, 1]), "chi2": chi2, "dof": len(x) - 2}


def gate_of(measures: pd.DataFrame) -> pd.DataFrame:
    """Per (Γ, measure), the δ → 0 intercept of a weighted linear fit over the δ measured,
    and the drift (the fitted value at FIT_AT minus the intercept, b·FIT_AT)."""
    rows = []
    for (gamma, measure), m in measures.groupby(["gamma", "measure"], sort=False):
        m = m.sort_values("delta", ascending=False)
        ok = np.isfinite(m["err"].to_numpy()) & (m["err"].to_numpy() > 0)
        m = m[ok]
        if len(m) < 2:
            continue
        fit = weighted_line(m["delta"].to_numpy(), m["value"].to_numpy(), m["err"].to_numpy())
        at = dict(zip(m["delta"], zip(m["value"], m["err"])))
        rows.append(
            {
                "gamma": gamma, "measure": measure, "deltas": len(m), "chains": int(m["chains"].min()),
                "at_0.0062": at.get(0.0062, (np.nan,))[0], "at_0.0062_err": at.get(0.0062, (np.nan, np.nan))[1],
                "at_0.003": at.get(0.003, (np.nan,))[0], "at_0.003_err": at.get(0.003, (np.nan, np.nan))[1],
                "at_0.0015": at.get(0.0015, (np.nan,))[0], "at_0.0015_err": at.get(0.0015, (np.nan, np.nan))[1],
                "intercept": fit["a"], "intercept_err": fit["a_err"], "slope": fit["b"], "slope_err": fit["b_err"],
                "drift": fit["b"] * FIT_AT, "drift_err": fit["b_err"] * FIT_AT, "drift_z": fit["b"] / fit["b_err"],
                "chi2": fit["chi2"], "dof": fit["dof"],
            }
        )  # fmt: skip
    return pd.DataFrame(rows)


LABELS = {
    "phi": ("φ", 4), "arches_per_particle": ("arches per particle", 4), "mean_arch_size": ("mean arch size", 3),
    "s_D2": ("⟨s⟩ at D = 2", 2), "s_D2.5": ("⟨s⟩ at D = 2.5", 1), "s_D3": ("⟨s⟩ at D = 3", 1),
    f"hazard{HAZARD_SPLIT}_D2": (f"hazard, k < {HAZARD_SPLIT}, D = 2", 4),
    f"hazard{HAZARD_SPLIT}_D2.5": (f"hazard, k < {HAZARD_SPLIT}, D = 2.5", 4),
    f"hazard{HAZARD_SPLIT}_D3": (f"hazard, k < {HAZARD_SPLIT}, D = 3", 4),
    # n(k) per particle falls about fivefold per k: digits enough for its errors.
    **{f"nk{k}_pp": (f"n({k}) per particle", 4 if k < 4 else 5) for k in NK_SIZES},
    f"nk{NK_TOP}plus_pp": (f"n({NK_TOP}+) per particle", 6),
}  # fmt: skip


def label_of(measure: str) -> tuple[str, int]:
    """A measure's name in the tables and its digits; a hopper's packing measure
    (``phi_D2``) is named with the opening its scene was built for."""
    if measure in LABELS:
        return LABELS[measure]
    base, _, opening = measure.rpartition("_D")
    if base in LABELS:
        name, digits = LABELS[base]
        return f"{name} (D = {opening} scene)", digits
    return measure, 4


def pm(value: float, err: float, digits: int) -> str:
    if not np.isfinite(value):
        return "–"
    return f"{value:.{digits}f} ± {err:.{digits}f}"


def gate_text(gate: pd.DataFrame, cells: pd.DataFrame | None) -> str:
    rows = []
    for _, r in gate.iterrows():
        name, digits = label_of(r["measure"])
        rows.append(
            [
                f"{r['gamma']:g}", name, int(r["chains"]), pm(r["at_0.0062"], r["at_0.0062_err"], digits),
                pm(r["at_0.003"], r["at_0.003_err"], digits), pm(r["at_0.0015"], r["at_0.0015_err"], digits),
                pm(r["intercept"], r["intercept_err"], digits), pm(r["drift"], r["drift_err"], digits),
                f"{r['drift_z']:+.1f}", f"{r['chi2']:.1f}" if r["dof"] > 0 else "–",
            ]
        )  # fmt: skip
    head = ["Γ", "measure", "chains", "δ = 0.0062", "δ = 0.003", "δ = 0.0015", "δ → 0 (intercept)",
            "drift at 0.0062", "drift / error", "χ² (1 dof)"]  # fmt: skip
    text = markdown(pd.DataFrame(rows, columns=head), index=False)
    if cells is not None and len(cells):
        cost = cells.groupby(["gamma", "delta"]).agg(
            chains=("chain", "size"), packings=("packings", "sum"), discharges=("discharges", "sum"),
            disks_out=("disks_out", "sum"), cpu_s=("cpu_s", "sum"),
        ).reset_index()  # fmt: skip
        cost["cpu_s"] = cost["cpu_s"].round().astype(int)
        text += "\n\n" + markdown(cost, index=False) + f"\n\ntotal CPU: {cells['cpu_s'].sum():.0f} s\n"
    return text


def equilibration_of(series: pd.DataFrame) -> pd.DataFrame:
    """φ of every tap (equilibration and production) averaged over windows of taps
    (EQUILIBRATION_WINDOWS) and over the chains, with the standard error of the chains'
    window means: whether a chain had settled before its first saved packing."""
    labels = [f"taps {a}–{b - 1}" for a, b in zip(EQUILIBRATION_WINDOWS[:-1], EQUILIBRATION_WINDOWS[1:])]
    window = pd.cut(series["tap"], EQUILIBRATION_WINDOWS, right=False, labels=labels)
    per_chain = series.groupby(["gamma", "delta", "chain", window], observed=True)["phi"].mean().reset_index()
    table = per_chain.groupby(["gamma", "delta", "tap"], observed=True)["phi"].agg(["mean", "sem", "size"])
    table = table.reset_index().rename(columns={"tap": "taps", "mean": "phi", "sem": "phi_sem", "size": "chains"})
    table["taps"] = table["taps"].astype(str)
    return table


def cmd_tables(args: argparse.Namespace) -> None:
    data = Path(args.data)
    packings = pd.read_csv(data / "packings.csv.gz")
    discharges = pd.read_csv(data / "discharges.csv.gz")
    cells = pd.read_csv(data / "cells.csv") if (data / "cells.csv").exists() else None
    measures = measures_of(packings, discharges)
    measures.to_csv(data / "measures.csv", index=False, float_format="%.7g")
    gate = gate_of(measures)
    gate.to_csv(data / "gate.csv", index=False, float_format="%.7g")
    text = gate_text(gate, cells)
    if (data / "series.csv.gz").exists():
        settle = equilibration_of(pd.read_csv(data / "series.csv.gz"))
        settle.to_csv(data / "equilibration.csv", index=False, float_format="%.7g")
        wide = settle.assign(phi=[pm(v, e, 4) for v, e in zip(settle["phi"], settle["phi_sem"])])
        wide = wide.pivot(index=["gamma", "delta"], columns="taps", values="phi")
        order = [f"taps {a}–{b - 1}" for a, b in zip(EQUILIBRATION_WINDOWS[:-1], EQUILIBRATION_WINDOWS[1:])]
        wide = wide[[c for c in order if c in wide.columns]].fillna("").reset_index()
        text += "\nφ over windows of taps (mean of the chains ± their standard error):\n\n" + markdown(
            wide, index=False
        )
        text += "\n"
    (data / "report.txt").write_text(text)
    print(text)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run the cells (resumable)")
    run.add_argument("out")
    run.add_argument("--chains", type=int, default=8, help="rounds: chains per (scene, Γ, δ)")
    run.add_argument("--gammas", type=float, nargs="+", default=list(GAMMAS))
    run.add_argument("--deltas", type=float, nargs="+", default=list(DELTAS))
    run.add_argument(
        "--scene", nargs="+", default=["box"], metavar="SCENE[:FIRST]",
        help=f"scenes ({', '.join(SCENES)}), taken in turn within each round; box:7 starts the box at chain 7",
    )  # fmt: skip
    run.add_argument("--until", metavar="HH:MM", help="start no round that the last one's time says ends after (UTC)")
    report = sub.add_parser("report", help="collect one scene's cells done into --data, then the tables")
    report.add_argument("out")
    report.add_argument("--scene", default="box", choices=SCENES)
    report.add_argument("--data", help="default docs/data/delta_gate (box), docs/data/delta_gate/SCENE (others)")
    tables = sub.add_parser("tables", help="the tables from the committed data alone")
    tables.add_argument("--data", default="docs/data/delta_gate")
    args = ap.parse_args()
    {"run": cmd_run, "report": cmd_report, "tables": cmd_tables}[args.command](args)


if __name__ == "__main__":
    main()

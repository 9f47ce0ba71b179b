"""Markdown tables of a study folder against the paper (for docs/comparison.md).

Usage: python scripts/comparison_tables.py STUDY_DIR
"""

from __future__ import annotations

import sys


from granjam import reproduce


def main() -> None:
    out = sys.argv[1]
    tables = reproduce.report(out)
    phi = tables["phi"].sort_values("gamma")
    paper = reproduce.paper_table1()
    paper_phi = paper[["gamma", "phi"]].drop_duplicates().set_index("gamma")["phi"] if paper is not None else {}
    print("| Γ | φ granjam | φ paper | arches per particle | mean arch size | packings | wall s per tap (2 replicas, 2 threads) |")
    print("|---|---|---|---|---|---|---|")
    for _, r in phi.iterrows():
        pp = paper_phi.get(r["gamma"], float("nan")) if len(paper_phi) else float("nan")
        pp_text = "–" if pp != pp else f"{pp:.4f}"
        print(
            f"| {r['gamma']:g} | {r['phi']:.4f} ± {r['phi_sem']:.4f} | {pp_text} | "
            f"{r['arches_per_particle']:.4f} ± {r['arches_per_particle_sem']:.4f} | "
            f"{r['mean_arch_size']:.3f} ± {r['mean_arch_size_sem']:.3f} | {int(r['packings'])} | {r['seconds_per_tap']:.2f} |"
        )
    av = tables["avalanches"]
    print()
    ds = sorted(av["D"].unique())
    print("| Γ | " + " | ".join(f"⟨s⟩ D={d:g} (paper)" for d in ds) + " | discharges per D |")
    print("|---|" + "---|" * (len(ds) + 1))
    for g, grp in av.groupby("gamma"):
        cells = []
        for d in ds:
            r = grp[grp["D"] == d].iloc[0]
            sp = r.get("s_paper", float("nan"))
            cells.append(f"{r['s_mean']:.1f} ± {r['s_sem']:.1f}" + ("" if sp != sp else f" ({sp:g})"))
        print(f"| {g:g} | " + " | ".join(cells) + f" | {int(grp['discharges'].iloc[0])} |")
    pa = tables["p_arch"].pivot(index="gamma", columns="D", values="p_arch")
    print()
    print("| Γ | " + " | ".join(f"P_arch({d:g})" for d in pa.columns) + " |")
    print("|---|" + "---|" * len(pa.columns))
    for g, r in pa.iterrows():
        print(f"| {g:g} | " + " | ".join(f"{v:.4f}" for v in r.values) + " |")


if __name__ == "__main__":
    main()

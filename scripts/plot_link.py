#!/usr/bin/python3
"""Plots the single-link figures written by `satdem link --figure NAME --out DIR`.

Usage: plot_link.py --figure fig2|fig3|fig5|fig6 --csv DIR/figN.csv --out DIR/figN.png

The CSVs follow the law's convention (tension positive, water pressure compression positive);
the compression plots flip the signs and say so on their axes (MODEL.md conventions).
"""
import argparse
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def read(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        sys.exit(f"plot_link.py: {path}: no data rows")
    return {k: [float(r[k]) for r in rows] for k in rows[0]}


def by_saturation(d):
    groups = {}
    for i, sr in enumerate(d["S_r"]):
        g = groups.setdefault(sr, {k: [] for k in d})
        for k in d:
            g[k].append(d[k][i])
    return groups


def fig2(d, out):
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4))
    eps = [e * 1e3 for e in d["eps_n_tension"]]
    a.plot(eps, d["damage"], color="k")
    a.set_xlabel("normal strain eps_n [1e-3] (tension +)")
    a.set_ylabel("damage omega [-]")
    a.set_title("a) damage")
    b.plot(eps, [s / 1e6 for s in d["sigma_n_tension_Pa"]], color="k")
    b.set_xlabel("normal strain eps_n [1e-3] (tension +)")
    b.set_ylabel("normal stress sigma_n [MPa] (tension +)")
    b.set_title("b) tensile stress (secant unloading)")
    peak = max(d["sigma_n_tension_Pa"]) / 1e6
    b.axhline(peak, ls=":", color="gray")
    b.annotate(f"peak E eps_0 = {peak:.3g} MPa", (max(eps) * 0.35, peak * 0.93))
    for ax in (a, b):
        ax.grid(alpha=0.3)
    fig.suptitle("Fig. 2: a cohesive link in tension (S_r = 0)")
    fig.tight_layout()
    fig.savefig(out, dpi=120)


def fig3(d, out):
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.5))
    e = [-x * 1e2 for x in d["eps_n_tension"]]
    s = [-x / 1e6 for x in d["sigma_total_tension_Pa"]]
    for ax in (a, b):
        ax.plot(e, s, color="k", lw=1)
        ax.set_xlabel("compressive strain -eps_n [%] (compression +)")
        ax.set_ylabel("compressive stress -sigma_n [MPa] (compression +)")
        ax.grid(alpha=0.3)
    a.set_title("a) cyclic loading in the normal direction")
    b.set_xlim(-0.03, 0.35)
    b.set_ylim(-4, 80)
    b.set_title("b) zoom of region A (tension, A-B)")
    fig.suptitle("Fig. 3: cyclic compression of a dry link (phases A-B, B-C, C-D)")
    fig.tight_layout()
    fig.savefig(out, dpi=120)


def fig5(d, out):
    fig, a = plt.subplots(figsize=(7, 5))
    b = a.twinx()
    groups = by_saturation(d)
    styles = {0.0: "k", 0.44: "tab:blue"}
    for sr, g in groups.items():
        e = [-x * 1e2 for x in g["eps_n_tension"]]
        c = styles.get(sr, None)
        a.plot(e, [-x / 1e6 for x in g["sigma_total_tension_Pa"]], color=c, label=f"total stress, S_r = {sr:.0%}")
        if sr > 0:
            a.plot(e, [-x / 1e6 for x in g["sigma_n_tension_Pa"]], color=c, ls="--",
                   label=f"skeleton stress, S_r = {sr:.0%}")
            b.plot(e, [x / 1e6 for x in g["water_pressure_compression_Pa"]], color="tab:red", ls="-.",
                   label=f"water pressure p_w, S_r = {sr:.0%}")
    a.set_xlabel("compressive strain -eps_n [%] (compression +)")
    a.set_ylabel("compressive normal stress [MPa] (compression +)")
    b.set_ylabel("water pressure p_w [MPa] (compression +)", color="tab:red")
    h1, l1 = a.get_legend_handles_labels()
    h2, l2 = b.get_legend_handles_labels()
    a.legend(h1 + h2, l1 + l2, loc="upper left")
    a.grid(alpha=0.3)
    fig.suptitle("Fig. 5: dry link vs S_r = 44 % (water after the consolidation point)")
    fig.tight_layout()
    fig.savefig(out, dpi=120)


def fig6(d, out):
    fig, a = plt.subplots(figsize=(7, 5))
    for sr, g in by_saturation(d).items():
        s = [-x / 1e6 for x in g["sigma_n_tension_Pa"]]
        a.plot(s, [x / 1e6 for x in g["shear_cap_Pa"]], label=f"S_r = {sr:.0%}")
    a.set_xlabel("normal stress of the skeleton -sigma_n [MPa] (compression +)")
    a.set_ylabel("maximum shear stress sigma_s,max [MPa]")
    a.set_xlim(-5, 150)
    a.axvline(0, color="gray", lw=0.8)
    a.grid(alpha=0.3)
    a.legend(loc="lower right")
    fig.suptitle("Fig. 6: shear cap (eq. 24) for several saturation ratios, omega = 0")
    fig.tight_layout()
    fig.savefig(out, dpi=120)


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--figure", required=True, choices=["fig2", "fig3", "fig5", "fig6"])
    ap.add_argument("--csv", required=True)
    ap.add_argument("--out", required=True)
    args = ap.parse_args()
    {"fig2": fig2, "fig3": fig3, "fig5": fig5, "fig6": fig6}[args.figure](read(args.csv), args.out)


if __name__ == "__main__":
    main()

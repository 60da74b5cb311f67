#!/usr/bin/python3
"""Two campaigns of `satdem reproduce` side by side: the printed law and the recommended model.

Usage: /usr/bin/python3 scripts/compare_campaigns.py PRINTED_DIR RECOMMENDED_DIR OUT_DIR [TARGETS_TOML]
(`satdem reproduce` calls it with DIR/printed_law, DIR and DIR.)
Reads each DIR/summary.json (the judged targets) and DIR/runs/<run>/history.csv (compression
positive) and writes OUT_DIR/comparison.md (every target of both campaigns in one table) and
OUT_DIR/cmp_fig11_13_hydrostatic.png, cmp_fig12_triaxial_600MPa.png, cmp_fig14a_triaxial_100MPa.png,
cmp_fig14b_triaxial_200MPa.png and cmp_fig15_oedometric.png: the printed law dashed, the
recommended model solid, the targets' bands shaded (docs/MODEL.md, "The recommended model";
docs/CALIBRATION.md rows 23-35).
"""
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import campaign_data  # noqa: E402  (beside this script)
from campaign_data import COLORS, history  # noqa: E402

if len(sys.argv) < 4:
    sys.exit(__doc__)
PRINTED, RECOMMENDED, OUT = sys.argv[1:4]
HERE = os.path.dirname(os.path.abspath(__file__))
TARGETS = sys.argv[4] if len(sys.argv) > 4 else os.path.join(HERE, "..", "validation", "targets.toml")
targets = campaign_data.load_targets(TARGETS)
os.makedirs(OUT, exist_ok=True)

LAWS = [(PRINTED, "printed law", "--"), (RECOMMENDED, "recommended", "-")]


def summary(campaign):
    path = os.path.join(campaign, "summary.json")
    if not os.path.exists(path):
        sys.exit(f"{path}: no summary.json (run `satdem reproduce --out {campaign}` first)")
    with open(path) as f:
        return json.load(f)


def band(ax, section, key, label):
    campaign_data.band(ax, campaign_data.target(targets, section, key), label=label, shade="0.88", ls=":")


def save(fig, ax, name, title, xlabel, ylabel):
    ax.set(xlabel=xlabel, ylabel=ylabel, title=title)
    if ax.get_legend_handles_labels()[0]:  # a quick campaign lacks some runs
        ax.legend(fontsize=7, ncol=2)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(os.path.join(OUT, name), dpi=110)
    plt.close(fig)


# the judged targets of both campaigns, in one table
a, b = summary(PRINTED), summary(RECOMMENDED)
rows_b = {t["name"]: t for t in b["targets"]}


def cell(t):
    if t is None:
        return "-", "-"
    v = t.get("value")
    value = "-" if v is None else f"{v:.4g}"
    verdict = "-" if t.get("pass") is None else ("pass" if t["pass"] else "**FAIL**")
    return value, verdict


passed = [sum(1 for t in s["targets"] if t.get("pass") is True) for s in (a, b)]
judged = [sum(1 for t in s["targets"] if t.get("pass") is not None) for s in (a, b)]
lines = [
    "# The printed law and the recommended model side by side",
    "",
    f"Printed law: {passed[0]} of {judged[0]} judged targets. Recommended model: "
    f"{passed[1]} of {judged[1]}."
    + "".join(f" {name}'s keys beside its scenarios': " + " ".join(f"`{o}`" for o in keys) + "."
              for name, keys in (("The printed law", a.get("law_keys", []) + a.get("overrides", [])),
                                 ("The recommended model", b.get("law_keys", []) + b.get("overrides", [])))
              if keys),
    "",
    "| target | kind | target value | tolerance | printed law | | recommended | |",
    "|---|---|---|---|---|---|---|---|",
]
for t in a["targets"]:
    va, pa = cell(t)
    vb, pb = cell(rows_b.get(t["name"]))
    lines.append(f"| `{t['name']}` | {t['kind']} | {t['target']} | {t['tolerance']} | {va} | {pa} | {vb} | {pb} |")
lines += ["", "Peaks of the triaxial tests [MPa] (the largest deviatoric stress of the history rows, to 12 % of "
          "deviatoric strain; summary.json takes it at every step):", "",
          "| P_c [MPa] | S_r [%] | printed law | recommended |", "|---|---|---|---|"]
for pc in (100, 200, 600):
    for s in (0, 44, 78, 100):
        peaks = []
        for campaign, _, _ in LAWS:
            h = history(campaign, f"triaxial{pc}_sr{s}")
            dev = [q for q, ph in zip(h["deviatoric_stress_MPa"], h["phase"]) if ph == "deviatoric"] if h else []
            peaks.append(f"{max(dev):.0f}" if dev else "-")
        if peaks != ["-", "-"]:
            lines.append(f"| {pc} | {s} | {peaks[0]} | {peaks[1]} |")
lines += ["", "Figures (the printed law dashed, the recommended model solid):", ""]
for name in ("cmp_fig12_triaxial_600MPa", "cmp_fig14a_triaxial_100MPa", "cmp_fig14b_triaxial_200MPa",
             "cmp_fig11_13_hydrostatic", "cmp_fig15_oedometric"):
    lines.append(f"![{name}]({name}.png)")
tmp = os.path.join(OUT, "comparison.md.tmp")
with open(tmp, "w") as f:
    f.write("\n".join(lines) + "\n")
os.replace(tmp, os.path.join(OUT, "comparison.md"))  # atomic


def triaxial(pc, sats, name, title, bands):
    fig, ax = plt.subplots(figsize=(7, 5))
    for campaign, law, ls in LAWS:
        for s in sats:
            h = history(campaign, f"triaxial{pc}_sr{s}")
            if h:
                dev = [i for i, ph in enumerate(h["phase"]) if ph == "deviatoric"]
                ax.plot([h["deviatoric_axial_strain"][i] for i in dev], [h["deviatoric_stress_MPa"][i] for i in dev],
                        color=COLORS[s], ls=ls, label=f"{law}, S_r = {s} %")
    for section, key, lab in bands:
        band(ax, section, key, lab)
    save(fig, ax, name, title, "axial strain of the deviatoric phase (compression positive)",
         "deviatoric stress [MPa]")


triaxial(600, (0, 44, 78, 100), "cmp_fig12_triaxial_600MPa.png", "Triaxial, P_c = 600 MPa (Fig. 12)",
         [("triaxial_600MPa", "peak_deviatoric_stress_dry_MPa", "target, dry"),
          ("triaxial_600MPa", "peak_deviatoric_stress_saturated_MPa", "target, saturated")])
triaxial(100, (0, 44, 78, 100), "cmp_fig14a_triaxial_100MPa.png", "Triaxial, P_c = 100 MPa (Fig. 14a)",
         [("triaxial_100MPa", "peak_deviatoric_stress_dry_MPa", "target, dry")])
triaxial(200, (0, 44, 78, 100), "cmp_fig14b_triaxial_200MPa.png", "Triaxial, P_c = 200 MPa (Fig. 14b)", [])

fig, ax = plt.subplots(figsize=(7, 5))
for campaign, law, ls in LAWS:
    for s in (0, 44, 78, 93, 100):
        h = history(campaign, f"hydrostatic_sr{s}")
        if h:
            ax.plot(h["volumetric_strain"], h["mean_stress_MPa"], color=COLORS[s], ls=ls, label=f"{law}, S_r = {s} %")
ax.axhline(600, color="k", lw=0.8, ls=":")
save(fig, ax, "cmp_fig11_13_hydrostatic.png", "Hydrostatic compression (Figs. 11, 13)",
     "volumetric strain (compression positive)", "mean stress [MPa]")

fig, ax = plt.subplots(figsize=(7, 5))
for campaign, law, ls in LAWS:
    for s in (0, 44, 78, 100):
        h = history(campaign, f"oedometric_sr{s}")
        if h:
            ax.plot(h["volumetric_strain"], h["mean_stress_MPa"], color=COLORS[s], ls=ls, label=f"{law}, S_r = {s} %")
save(fig, ax, "cmp_fig15_oedometric.png", "Quasi-oedometric compression (Fig. 15)",
     "volumetric strain (compression positive)", "mean stress [MPa]")
print(f"compare_campaigns: {passed[0]} and {passed[1]} judged targets pass -> {os.path.join(OUT, 'comparison.md')}")

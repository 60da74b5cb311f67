#!/usr/bin/python3
"""Figures of `satdem reproduce` in the manner of the paper's Figs. 9 to 15.

Usage: /usr/bin/python3 scripts/plot_campaign.py OUT_DIR [TARGETS_TOML]   (default: validation/targets.toml)
Reads OUT_DIR/runs/<run>/history.csv (compression positive) and writes OUT_DIR/figNN_*.png.
"""
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import campaign_data  # noqa: E402  (beside this script)
import satdem_vtp  # noqa: E402  (beside this script)
from campaign_data import COLORS  # noqa: E402

OUT = sys.argv[1]
HERE = os.path.dirname(os.path.abspath(__file__))
TARGETS = sys.argv[2] if len(sys.argv) > 2 else os.path.join(HERE, "..", "validation", "targets.toml")
targets = campaign_data.load_targets(TARGETS)


def history(run):
    return campaign_data.history(OUT, run)


def target(section, key):
    return campaign_data.target(targets, section, key)


def band(ax, t, label=None):
    campaign_data.band(ax, t, label=label)


def save(fig, name):
    fig.tight_layout()
    fig.savefig(os.path.join(OUT, name), dpi=110)
    plt.close(fig)


# Fig. 9: uniaxial compression and tension
fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
for s in (0, 100):
    h = history(f"uniaxial_compression_sr{s}")
    if h:
        axes[0].plot(h["axial_strain"], h["stress_z_MPa"], color=COLORS[s], label=f"S_r = {s} %: axial")
        axes[0].plot(h["strain_x"], h["stress_z_MPa"], color=COLORS[s], ls=":", label=f"S_r = {s} %: lateral")
    h = history(f"uniaxial_tension_sr{s}")
    if h:
        axes[1].plot([-e for e in h["axial_strain"]], [-v for v in h["stress_z_MPa"]], color=COLORS[s], label=f"S_r = {s} %")
band(axes[0], target("uniaxial", "compressive_strength_MPa"), label="target f_c")
band(axes[1], target("uniaxial", "tensile_strength_MPa"), label="target f_t")
axes[0].set(xlabel="strain (compression positive)", ylabel="axial stress [MPa] (compression positive)",
            title="Uniaxial compression (Fig. 9)")
axes[1].set(xlabel="axial strain (tension positive)", ylabel="axial stress [MPa] (tension positive)",
            title="Uniaxial tension")
for ax in axes:
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
save(fig, "fig09_uniaxial.png")

# Figs. 11 and 13: hydrostatic compression
fig, ax = plt.subplots(figsize=(6.5, 4.8))
for s in (0, 44, 78, 93, 100):
    h = history(f"hydrostatic_sr{s}")
    if h:
        ax.plot(h["volumetric_strain"], h["mean_stress_MPa"], color=COLORS[s], label=f"S_r = {s} %")
ax.axhline(600, color="k", lw=0.8, ls=":")
bound = targets.get("experiment", {}).get("dry_volumetric_strain_at_650MPa_max")
if bound:
    ax.axvline(bound, color="tab:red", lw=1, ls="--", label=f"dry bound at 650 MPa: {bound}")
t = target("hydrostatic_600MPa", "relative_volumetric_strain_difference")
h0 = history("hydrostatic_sr0")
if t and h0:
    p, e = h0["mean_stress_MPa"], h0["volumetric_strain"]
    ev0 = next((e[i - 1] + (e[i] - e[i - 1]) * (600 - p[i - 1]) / (p[i] - p[i - 1])
                for i in range(1, len(p)) if p[i - 1] < 600 <= p[i]), None)
    if ev0:
        lo, hi = ev0 * (1 - t["value"] - t["abs_tol"]), ev0 * (1 - t["value"] + t["abs_tol"])
        ax.plot([lo, hi], [600, 600], color="tab:blue", lw=6, alpha=0.35, label="target: saturated at 600 MPa")
ax.set(xlabel="volumetric strain (compression positive)", ylabel="mean stress [MPa]",
       title="Hydrostatic compression (Figs. 11, 13)")
ax.legend(fontsize=8)
ax.grid(alpha=0.3)
save(fig, "fig11_13_hydrostatic.png")


def triaxial(pc, sats, name, title, tgt=None):
    fig, ax = plt.subplots(figsize=(6.5, 4.8))
    for s in sats:
        h = history(f"triaxial{pc}_sr{s}")
        if h:
            dev = [i for i, ph in enumerate(h["phase"]) if ph == "deviatoric"]
            ax.plot([h["deviatoric_axial_strain"][i] for i in dev], [h["deviatoric_stress_MPa"][i] for i in dev],
                    color=COLORS[s], label=f"S_r = {s} %")
    h = history(f"triaxial{pc}_sr0_half_rate")
    if h:
        dev = [i for i, ph in enumerate(h["phase"]) if ph == "deviatoric"]
        ax.plot([h["deviatoric_axial_strain"][i] for i in dev], [h["deviatoric_stress_MPa"][i] for i in dev],
                color=COLORS[0], ls="--", label="S_r = 0 %, half rate")
    for section, key, lab in tgt or []:
        band(ax, target(section, key), label=lab)
    ax.set(xlabel="axial strain of the deviatoric phase (compression positive)", ylabel="deviatoric stress [MPa]",
           title=title)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    save(fig, name)


triaxial(600, (0, 44, 78, 100), "fig12_triaxial_600MPa.png", "Triaxial, P_c = 600 MPa (Fig. 12)",
         [("triaxial_600MPa", "peak_deviatoric_stress_dry_MPa", "target, dry"),
          ("triaxial_600MPa", "peak_deviatoric_stress_saturated_MPa", "target, saturated")])
triaxial(100, (0, 44, 78, 100), "fig14a_triaxial_100MPa.png", "Triaxial, P_c = 100 MPa (Fig. 14a)",
         [("triaxial_100MPa", "peak_deviatoric_stress_dry_MPa", "target, dry")])
triaxial(200, (0, 44, 78, 100), "fig14b_triaxial_200MPa.png", "Triaxial, P_c = 200 MPa (Fig. 14b)")

# Fig. 15: quasi-oedometric compression
fig, ax = plt.subplots(figsize=(6.5, 4.8))
any_oedo = False
for s in (0, 44, 78, 100):
    h = history(f"oedometric_sr{s}")
    if h:
        any_oedo = True
        ax.plot(h["volumetric_strain"], h["mean_stress_MPa"], color=COLORS[s], label=f"S_r = {s} %")
if any_oedo:
    ax.set(xlabel="volumetric strain (compression positive)", ylabel="mean stress [MPa]",
           title="Quasi-oedometric compression (Fig. 15)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    save(fig, "fig15_oedometric.png")
else:
    plt.close(fig)


# Fig. 10: damage of the spheres after the uniaxial tests, a cut through the mid-plane y = const
def last_spheres(run):
    return satdem_vtp.last_spheres(os.path.join(OUT, "runs", run))


def summary_of(run):
    path = os.path.join(OUT, "runs", run, "summary.json")
    if not os.path.exists(path):
        return {}
    with open(path) as f:
        return json.load(f)


panels = [(r, t) for r, t in (("uniaxial_tension_sr0", "tension"), ("uniaxial_compression_sr0", "compression"))
          if last_spheres(r)]
if panels:
    from matplotlib.collections import PatchCollection
    from matplotlib.patches import Circle

    fig, axes = plt.subplots(1, len(panels), figsize=(5.4 * len(panels), 7.0))
    if len(panels) == 1:
        axes = [axes]
    for ax, (run, title) in zip(axes, panels):
        xyz, f = last_spheres(run)
        # initial positions: the cut is the same set of spheres as at the start
        x0 = [(p[0] - u[0], p[1] - u[1], p[2] - u[2]) for p, u in zip(xyz, f["displacement"])]
        ymid = 0.5 * (min(p[1] for p in x0) + max(p[1] for p in x0))
        circles, values = [], []
        for p, r, d in zip(x0, f["radius"], f["damage"]):
            h = abs(p[1] - ymid)
            if h < r:  # the sphere meets the plane: a disc of radius sqrt(r^2 - h^2)
                circles.append(Circle((p[0], p[2]), (r * r - h * h) ** 0.5))
                values.append(d)
        pc = PatchCollection(circles, cmap="coolwarm")
        pc.set_array(values)
        pc.set_clim(0, 1)
        ax.add_collection(pc)
        ax.set_xlim(min(p[0] for p in x0) - 0.004, max(p[0] for p in x0) + 0.004)
        ax.set_ylim(min(p[2] for p in x0) - 0.004, max(p[2] for p in x0) + 0.004)
        loc = summary_of(run).get("localisation")
        label = ""
        if loc:
            z0 = loc["band_low_m"]
            ax.axhspan(z0, z0 + loc["band_thickness_m"], color="k", alpha=0.12, zorder=0)
            label = f"\nband in grey: {100 * loc['broken_share_in_band']:.0f} % of the broken links"
        ax.set_aspect("equal")
        ax.set(xlabel="x [m] (initial positions)", ylabel="z [m]",
               title=f"uniaxial {title}, mid-plane cut (Fig. 10){label}")
        ax.title.set_fontsize(9)
    fig.colorbar(pc, ax=list(axes), label="sphere damage (broken + omega of its links) / initial links")
    fig.savefig(os.path.join(OUT, "fig10_damage.png"), dpi=110)
    plt.close(fig)
print("plots written to", OUT)

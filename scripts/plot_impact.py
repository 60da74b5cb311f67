#!/usr/bin/python3
"""Figures of one impact run (test.type = "impact"), written into the run's folder:

  impact_velocity.png     the projectile's speed and the nose tip's depth below the struck face
                          against time (projectile.csv)
  impact_damage_cut.png   the spheres cut by the vertical mid-plane through the impact point at
                          the end of the run, at their final positions, coloured by damage
                          (broken links + omega of the intact ones, over the initial links), with
                          the projectile's outline

  /usr/bin/python3 scripts/plot_impact.py RUN_DIR

`satdem run` calls it at the end of an impact run (docs/TUTORIAL_IMPACT.md).
"""
import csv
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.collections import PatchCollection  # noqa: E402
from matplotlib.patches import Circle, Polygon  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import satdem_vtp  # noqa: E402  (beside this script)


def read_projectile(run):
    with open(os.path.join(run, "projectile.csv")) as f:
        rows = list(csv.DictReader(f))
    return {k: [float(r[k]) for r in rows] for k in rows[0]} if rows else {}


def outline(proj, tip, back_axis):
    """The projectile's meridian outline in the x-z plane (its axis in that plane)."""
    d, length, shape = proj["diameter_m"], proj["length_m"], proj["shape"]
    a = 0.5 * d
    pts = []  # (xi, rho) along the upper boundary from the tip to the back
    if shape == "sphere":
        pts = [(a - a * math.cos(t), a * math.sin(t)) for t in [k * math.pi / 40 for k in range(41)]]
    elif shape == "flat":
        pts = [(0, 0), (0, a), (length, a), (length, 0)]
    else:
        r = proj["crh"] * d
        ln = math.sqrt(2 * r * a - a * a)
        pts = [(x, math.sqrt(r * r - (ln - x) ** 2) - (r - a)) for x in [ln * k / 40 for k in range(41)]]
        pts += [(length, a), (length, 0)]
    # the radial direction in the plane: normal to the axis, within x-z
    bx, bz = back_axis[0], back_axis[2]
    nrm = math.hypot(bx, bz) or 1.0
    bx, bz = bx / nrm, bz / nrm
    rx, rz = bz, -bx
    upper = [(tip[0] + xi * bx + rho * rx, tip[2] + xi * bz + rho * rz) for xi, rho in pts]
    lower = [(tip[0] + xi * bx - rho * rx, tip[2] + xi * bz - rho * rz) for xi, rho in reversed(pts)]
    return upper + lower


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    run = sys.argv[1]
    with open(os.path.join(run, "summary.json")) as f:
        summary = json.load(f)
    p = read_projectile(run)
    if not p:
        sys.exit(f"{run}/projectile.csv has no rows")
    t_ms = [1e3 * t for t in p["time_s"]]

    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    ax.plot(t_ms, p["speed_m_s"], color="C0", label="speed")
    ax.set(xlabel="time [ms]", ylabel="projectile speed [m/s]")
    ax.set_ylim(0, 1.05 * max(p["speed_m_s"]))
    ax2 = ax.twinx()
    ax2.plot(t_ms, [1e3 * d for d in p["depth_m"]], color="C3", ls="--", label="tip depth")
    ax2.set_ylabel("nose tip depth below the struck face [mm]")
    thickness = summary["sample"]["box_size_m"][2] if "box_size_m" in summary.get("sample", {}) else None
    lines = ax.get_lines() + ax2.get_lines()
    if thickness:
        ax2.axhline(1e3 * thickness, color="C3", lw=0.6, alpha=0.5)  # the rear face
    ax.legend(lines, [line.get_label() for line in lines], loc="lower left")
    verdict = "perforated" if summary.get("perforated") else "not perforated"
    ax.set_title(f"{summary.get('name', '')}: {summary['striking_velocity_m_s']:.0f} m/s, {verdict}, "
                 f"residual {summary['residual_velocity_m_s']:.0f} m/s", fontsize=9)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(os.path.join(run, "impact_velocity.png"), dpi=110)
    plt.close(fig)

    spheres = satdem_vtp.last_spheres(run)
    if spheres is None:
        print(f"{run}: no spheres_*.vtp, no damage cut")
        return
    xyz, f = spheres
    ycut = summary["projectile"]["initial_tip_m"][1]
    circles, values = [], []
    for q, r, d in zip(xyz, f["radius"], f["damage"]):
        h = abs(q[1] - ycut)
        if h < r:
            circles.append(Circle((q[0], q[2]), math.sqrt(r * r - h * h)))
            values.append(d)
    fig, ax = plt.subplots(figsize=(8.0, 4.4))
    pc = PatchCollection(circles, cmap="inferno_r")
    pc.set_array(values)
    pc.set_clim(0, 1)
    ax.add_collection(pc)
    tip = (p["tip_x_m"][-1], p["tip_y_m"][-1], p["tip_z_m"][-1])
    v0 = summary["projectile"]["initial_velocity_m_s"]
    speed = math.sqrt(sum(c * c for c in v0))
    back = [-c / speed for c in v0]
    ax.add_patch(Polygon(outline(summary["projectile"], tip, back), closed=True, fc="0.6",
                         ec="k", lw=0.8, alpha=0.8))
    xs = [q[0] for q in xyz]
    zs = [q[2] for q in xyz]
    lo_z = min(min(zs), tip[2])
    ax.set_xlim(min(xs) - 0.005, max(xs) + 0.005)
    ax.set_ylim(lo_z - 0.005, max(max(zs), tip[2] + summary["projectile"]["length_m"]) + 0.005)
    ax.set_aspect("equal")
    ax.set(xlabel="x [m]", ylabel="z [m]",
           title=f"mid-plane y = {ycut:.3f} m at t = {1e3 * summary['simulated_time_s']:.3f} ms "
                 f"(final positions)")
    ax.title.set_fontsize(9)
    fig.colorbar(pc, ax=ax, label="sphere damage", shrink=0.8)
    fig.tight_layout()
    fig.savefig(os.path.join(run, "impact_damage_cut.png"), dpi=110)
    plt.close(fig)
    print(f"{run}: impact_velocity.png, impact_damage_cut.png")


if __name__ == "__main__":
    main()

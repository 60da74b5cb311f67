#!/usr/bin/python3
"""Figures of an impact study (`satdem impact-study`), written into the study's folder from its
summary.json (the runs, the Recht-Ipson fits and Forrestal's curve, all computed by satdem):

  residual_velocity.png   residual against striking velocity per saturation case, with the
                          Recht-Ipson fit (p = 2) and its ballistic limit, or the bounds of the
                          limit where there is no fit
  penetration_depth.png   penetration depth into the thick target against striking velocity per
                          case, beside Forrestal's equation

  /usr/bin/python3 scripts/plot_impact_study.py STUDY_DIR

`satdem impact-study` calls it once its runs are done (docs/TUTORIAL_IMPACT.md, "The study").
"""
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    study = sys.argv[1]
    with open(os.path.join(study, "summary.json")) as f:
        s = json.load(f)
    cases = s["cases"]
    colours = {c["name"]: f"C{k}" for k, c in enumerate(cases)}
    runs = [r for r in s["runs"] if r.get("completed")]

    fig, ax = plt.subplots(figsize=(6.8, 4.6))
    v_max = max(s["velocities_m_s"])
    for c in cases:
        name, col = c["name"], colours[c["name"]]
        rows = [r for r in runs if r["sweep"] == "perforation" and r["case"] == name]
        fit = s["recht_ipson"][name]
        label = f"{name}: {c['label']}"
        if fit["fitted"]:
            label += f", v_bl = {fit['ballistic_limit_m_s']:.0f} m/s"
            curve = fit["curve"]
            ax.plot([p[0] for p in curve], [p[1] for p in curve], color=col, lw=1.2)
        else:
            lo, hi = fit["fastest_not_perforating_m_s"], fit["slowest_perforating_m_s"]
            if hi:
                label += f", no fit: v_bl in ({lo or 0:.0f}, {hi:.0f})"
            else:
                label += f", no perforation: v_bl > {lo:.0f}" if lo else ", no run"
            for b in (lo, hi):
                if b:
                    ax.axvline(b, color=col, lw=0.7, ls=":")
        perf = [r for r in rows if r.get("perforated")]
        stop = [r for r in rows if not r.get("perforated")]
        ax.plot([r["velocity_m_s"] for r in perf], [r["residual_velocity_m_s"] for r in perf], "o",
                color=col, label=label)
        ax.plot([r["velocity_m_s"] for r in stop], [0 for _ in stop], "x", color=col, ms=7)
    ax.plot([0, 1.05 * v_max], [0, 1.05 * v_max], color="0.7", lw=0.6, ls="--", label="v_r = v_s")
    ax.set(xlabel="striking velocity v_s [m/s]", ylabel="residual velocity v_r [m/s]",
           xlim=(0, 1.05 * v_max), ylim=(0, 1.05 * v_max))
    ax.set_title("Residual velocity; lines: Recht-Ipson fits v_r = a (v_s^2 - v_bl^2)^(1/2); "
                 "x: not perforated", fontsize=8)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    fig.savefig(os.path.join(study, "residual_velocity.png"), dpi=110)
    plt.close(fig)

    thick = [r for r in runs if r["sweep"] == "thick"]
    if not thick and not s["thick_velocities_m_s"]:
        return
    fig, ax = plt.subplots(figsize=(6.8, 4.6))
    fr = s["forrestal"]
    if fr.get("applies") and fr.get("curve"):
        i = fr["inputs"]
        ax.plot([p[0] for p in fr["curve"]], [1e3 * p[1] for p in fr["curve"]], color="k", lw=1.2,
                label=f"Forrestal et al. (f_c = {i['f_c_MPa']:g} MPa, rho = {i['density_kg_m3']:g})")
    for c in cases:
        name, col = c["name"], colours[c["name"]]
        rows = [r for r in thick if r["case"] == name]
        held = [r for r in rows if not r.get("perforated") and not r.get("still_moving")]
        moving = [r for r in rows if not r.get("perforated") and r.get("still_moving")]
        through = [r for r in rows if r.get("perforated")]
        ax.plot([r["velocity_m_s"] for r in held],
                [1e3 * r["depth_at_tenth_speed_m"] for r in held], "o", color=col,
                label=f"{name}: {c['label']}")
        ax.plot([r["velocity_m_s"] for r in held], [1e3 * r["penetration_depth_m"] for r in held],
                "_", color=col, ms=10)
        if moving:
            ax.plot([r["velocity_m_s"] for r in moving],
                    [1e3 * r["penetration_depth_m"] for r in moving], "o", mfc="none", color=col,
                    label=f"{name}: still moving at the end (deepest reach, a lower bound)")
        if through:
            ax.plot([r["velocity_m_s"] for r in through],
                    [1e3 * r["target_thickness_m"] for r in through], "^", mfc="none", color=col,
                    label=f"{name}: perforated (the target's thickness)")
    ax.set(xlabel="striking velocity v_s [m/s]", ylabel="penetration depth [mm]", xlim=(0, None),
           ylim=(0, None))
    ax.set_title("Penetration into the thick target: the depth where the projectile has slowed "
                 "to v_s / 10\n(dash: its deepest reach at the end of the run)", fontsize=8)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    fig.savefig(os.path.join(study, "penetration_depth.png"), dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    main()

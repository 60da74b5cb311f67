#!/usr/bin/python3
"""Convergence of an impact run with the sphere size (docs/TUTORIAL_IMPACT.md, "Convergence").

Runs the impact scenario on one slab at one striking speed for several sphere sizes (radii
uniform in [r_min, r_max], the shipped ratio 2) and packing seeds, each a `satdem run` of its
own, and writes DIR/convergence.json and DIR/convergence.md: per run the residual velocity,
whether it perforated, the crater diameters, the broken links, the spheres and the time step;
per size the mean and spread over the seeds, and the change of the mean residual velocity from
each size to the next smaller one.

    scripts/impact_convergence.py --out out/convergence   # 2-4, 1.5-3 mm (3 seeds), 1-2 mm
    scripts/impact_convergence.py --out out/c --sizes 4:2,2:1 --seeds 1 --velocity 900

The link parameters are the calibrated ones (params/r30a7.toml, fitted with the 2-4 mm
spheres) at every size: this measures what the discretisation changes, not a recalibration.
"""

import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


def parse_sizes(text):
    sizes = []
    for item in text.split(","):
        try:
            r_max, r_min = (float(v) for v in item.split(":"))
        except ValueError:
            sys.exit(f"impact_convergence: --sizes: '{item}' is not R_MAX:R_MIN in mm")
        if not (0 < r_min <= r_max):
            sys.exit(f"impact_convergence: --sizes: '{item}' needs 0 < R_MIN <= R_MAX")
        sizes.append((r_max, r_min))
    return sizes


def parse_list(text, kind, what):
    try:
        return [kind(v) for v in text.split(",")]
    except ValueError:
        sys.exit(f"impact_convergence: {what}: '{text}' is not a comma-separated list")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", required=True, help="output folder")
    ap.add_argument("--satdem", default=os.path.join(ROOT, "build", "satdem"))
    ap.add_argument("--scenario", default=os.path.join(ROOT, "scenarios", "impact_slab.toml"))
    ap.add_argument("--size-m", default="0.2,0.2,0.06", help="slab edges Lx,Ly,Lz [m]")
    ap.add_argument("--velocity", type=float, default=600.0, help="striking speed [m/s]")
    ap.add_argument("--duration", type=float, default=5e-4, help="simulated time [s]")
    ap.add_argument("--sizes", default="4:2,3:1.5,2:1",
                    help="R_MAX:R_MIN in mm, comma-separated (4-8 mm jams in a 60 mm slab)")
    ap.add_argument("--seeds", default="1,2,3", help="packing seeds (all but the finest size)")
    ap.add_argument("--finest-seeds", default="1", help="packing seeds of the finest size")
    ap.add_argument("--jobs", type=int, default=1,
                    help="runs at a time (each gets cores / jobs threads; the finest run "
                         "dominates, so 1 by default)")
    ap.add_argument("--set", action="append", default=[], help="a key=value for every run")
    a = ap.parse_args()

    sizes = parse_sizes(a.sizes)
    seeds = parse_list(a.seeds, int, "--seeds")
    finest_seeds = parse_list(a.finest_seeds, int, "--finest-seeds")
    edges = parse_list(a.size_m, float, "--size-m")
    if len(edges) != 3 or min(edges) <= 0:
        sys.exit("impact_convergence: --size-m needs three positive edges")
    if not (a.velocity > 0 and a.duration > 0 and a.jobs >= 1):
        sys.exit("impact_convergence: --velocity, --duration and --jobs must be positive")
    if not os.access(a.satdem, os.X_OK):
        sys.exit(f"impact_convergence: {a.satdem} is not an executable (build first, or --satdem)")
    finest = min(sizes, key=lambda s: s[1])
    runs = []
    for r_max, r_min in sizes:
        for seed in (finest_seeds if (r_max, r_min) == finest else seeds):
            runs.append({"r_max_mm": r_max, "r_min_mm": r_min, "seed": seed,
                         "name": f"r{r_min:g}-{r_max:g}mm_seed{seed}"})
    os.makedirs(os.path.join(a.out, "runs"), exist_ok=True)
    threads = max(1, (os.cpu_count() or 1) // a.jobs)
    started = time.time()
    done = [0]

    def run(r):
        d = os.path.join(a.out, "runs", r["name"])
        cmd = [a.satdem, "run", a.scenario, "--out", d, "--force", "--quiet", "--no-plots",
               "--threads", str(threads),
               "--set", "sample.size_m=[{},{},{}]".format(*edges),
               "--set", f"sample.r_min_m={r['r_min_mm'] / 1000}",
               "--set", f"sample.r_max_m={r['r_max_mm'] / 1000}",
               "--set", f"sample.seed={r['seed']}",
               "--set", f"projectile.velocity_m_s=[0,0,{-a.velocity}]",
               "--set", f"test.duration_s={a.duration}",
               "--set", "output.vtk_every=0", "--set", "output.progress=false"]
        for kv in a.set:
            cmd += ["--set", kv]
        with open(d + ".log", "w") as log:
            rc = subprocess.call(cmd, stdout=log, stderr=subprocess.STDOUT)
        done[0] += 1
        print(f"impact_convergence: {done[0]}/{len(runs)} {r['name']} "
              f"({'ok' if rc == 0 else 'failed, see ' + d + '.log'}; "
              f"{time.time() - started:.0f} s)", flush=True)
        if rc != 0:
            return dict(r, status="failed")
        with open(os.path.join(d, "summary.json")) as f:
            s = json.load(f)
        with open(os.path.join(d, "timing.json")) as f:
            t = json.load(f)
        return dict(r, status=s["status"], spheres=s["spheres"], steps=s["steps"],
                    time_step_s=s["simulated_time_s"] / max(1, s["steps"]),
                    residual_velocity_m_s=s["residual_velocity_m_s"],
                    final_speed_m_s=math.hypot(*s["final_velocity_m_s"]),
                    perforated=s["perforated"], left_target=s["left_target"],
                    penetration_depth_m=s["penetration_depth_m"],
                    front_crater_diameter_m=s["front_crater_diameter_m"],
                    rear_crater_diameter_m=s["rear_crater_diameter_m"],
                    broken_links=s["broken_links"], initial_links=s["initial_links"],
                    energy_balance_error=s.get("energy_balance_error"),
                    wall_time_s=t["wall_time_s"])

    print(f"impact_convergence: {len(runs)} runs, {a.jobs} at a time -> {a.out}", flush=True)
    with ThreadPoolExecutor(max_workers=a.jobs) as pool:
        results = list(pool.map(run, runs))

    levels = []
    for r_max, r_min in sizes:
        rs = [r for r in results if (r["r_max_mm"], r["r_min_mm"]) == (r_max, r_min)
              and r["status"] == "completed"]
        vr = [r["residual_velocity_m_s"] for r in rs]
        levels.append({"r_max_mm": r_max, "r_min_mm": r_min, "runs": len(rs),
                       "spheres": statistics.mean(r["spheres"] for r in rs) if rs else None,
                       "residual_mean_m_s": statistics.mean(vr) if vr else None,
                       "residual_sd_m_s": statistics.stdev(vr) if len(vr) > 1 else None,
                       "perforated": sum(r["perforated"] for r in rs)})
    levels.sort(key=lambda lv: -lv["r_min_mm"])
    for coarse, fine in zip(levels, levels[1:]):
        if coarse["residual_mean_m_s"] is not None and fine["residual_mean_m_s"] is not None:
            fine["change_from_coarser_m_s"] = fine["residual_mean_m_s"] - coarse["residual_mean_m_s"]
            fine["change_from_coarser_of_striking"] = fine["change_from_coarser_m_s"] / a.velocity
    scenario = os.path.abspath(a.scenario)
    if scenario.startswith(ROOT + os.sep):  # the repository's own: named from its root
        scenario = os.path.relpath(scenario, ROOT)
    out = {"scenario": scenario, "slab_size_m": edges, "striking_velocity_m_s": a.velocity,
           "duration_s": a.duration, "overrides": a.set, "runs": results, "levels": levels,
           "wall_time_s": time.time() - started}
    write_atomic(os.path.join(a.out, "convergence.json"), json.dumps(out, indent=2) + "\n")
    write_atomic(os.path.join(a.out, "convergence.md"), report(out))
    print(f"impact_convergence: wrote {a.out}/convergence.md and convergence.json")
    return 0 if all(r["status"] == "completed" for r in results) else 1


def fmt(v, spec):
    return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else format(v, spec)


def report(o):
    e = o["slab_size_m"]
    lines = [f"# Impact convergence with the sphere size\n",
             f"Slab {e[0] * 1000:g} x {e[1] * 1000:g} x {e[2] * 1000:g} mm, striking speed "
             f"{o['striking_velocity_m_s']:g} m/s, {o['duration_s'] * 1000:g} ms simulated, "
             f"scenario `{os.path.basename(o['scenario'])}`"
             + (f", overrides {', '.join(o['overrides'])}" if o["overrides"] else "") + ".\n",
             "| radii (mm) | runs | spheres | residual velocity mean (m/s) | spread (sd) | "
             "perforated | change from the coarser size |",
             "|---|---|---|---|---|---|---|"]
    for lv in o["levels"]:
        ch = lv.get("change_from_coarser_m_s")
        lines.append(
            f"| {lv['r_min_mm']:g}-{lv['r_max_mm']:g} | {lv['runs']} | {fmt(lv['spheres'], '.0f')} | "
            f"{fmt(lv['residual_mean_m_s'], '.1f')} | {fmt(lv['residual_sd_m_s'], '.1f')} | "
            f"{lv['perforated']}/{lv['runs']} | "
            + (f"{ch:+.1f} m/s ({100 * lv['change_from_coarser_of_striking']:+.1f} % of the striking "
               f"speed)" if ch is not None else "-") + " |")
    lines += ["", "| run | spheres | time step (s) | residual (m/s) | final speed (m/s) | "
              "perforated | front / rear crater (mm) | broken links | energy balance | wall (s) |",
              "|---|---|---|---|---|---|---|---|---|---|"]
    for r in o["runs"]:
        if r["status"] != "completed":
            lines.append(f"| {r['name']} | {r['status']} | | | | | | | | |")
            continue
        eb = r["energy_balance_error"]
        lines.append(
            f"| {r['name']} | {r['spheres']} | {r['time_step_s']:.3g} | "
            f"{r['residual_velocity_m_s']:.1f} | {r['final_speed_m_s']:.1f} | {r['perforated']} | "
            f"{1000 * r['front_crater_diameter_m']:.0f} / {1000 * r['rear_crater_diameter_m']:.0f} | "
            f"{r['broken_links']} of {r['initial_links']} | "
            f"{fmt(None if eb is None else 100 * eb, '+.2f')} % | {r['wall_time_s']:.0f} |")
    return "\n".join(lines) + "\n"


def write_atomic(path, text):
    fd, tmp = tempfile.mkstemp(dir=os.path.dirname(path) or ".", prefix=".tmp-")
    with os.fdopen(fd, "w") as f:
        f.write(text)
    os.replace(tmp, path)


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/env python3
"""Per-step cost of a run stepped from Python in chunks of 100 steps, against `satdem run`, on
the same scenario, in one session, interleaved (bench/RESULTS.md, "Python").

    PYTHONPATH=build/python /usr/bin/python3 bench/python_overhead.py [--runs 5] [--chunk 100]
        [--binary build/satdem] [--set key=value ...]
    PYTHONPATH=build/python /usr/bin/python3 bench/python_overhead.py --paired 500 [--chunk 100]
        (one process, two identical runs side by side: see paired())

Both write the same files (the CLI's and the module's outputs are the same bytes) and both are
timed the same way, from their timing.json (from the end of the set-up to the end of the run, so
the Python calls between chunks are inside it), over the steps: the loop's CPU time
(`loop_cpu_time_s`, the process's, which the other programs on a shared machine do not
inflate as they do the wall time) and its wall time. The Python side is also timed with
perf_counter around its advance() loop. One thread each (-j1, threads=1). Prints the medians and
the per-pair ratios Python / CLI; the CPU-time ratio is the one to quote.
"""
import argparse
import json
import os
import pathlib
import statistics
import subprocess
import sys
import tempfile
import time

import satdem

ROOT = pathlib.Path(__file__).resolve().parents[1]
DEFAULT_SETS = ["test.confining_pressure_MPa=100", "test.max_axial_strain=0.004", "output.vtk_every=0",
                "output.progress=false"]


def value(text):
    for cast in (int, float):
        try:
            return cast(text)
        except ValueError:
            pass
    return text


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--chunk", type=int, default=100)
    ap.add_argument("--binary", default=str(ROOT / "build" / "satdem"))
    ap.add_argument("--scenario", default=str(ROOT / "scenarios" / "triaxial.toml"))
    ap.add_argument("--baseline", default=None,
                    help="another satdem binary to time the same way, interleaved (e.g. a build of an earlier commit)")
    ap.add_argument("--set", action="append", default=None, help="key=value (default: %s)" % " ".join(DEFAULT_SETS))
    ap.add_argument("--paired", type=int, default=0, metavar="STEPS",
                    help="instead: one process, two identical runs stepped alternately, STEPS steps in "
                         "one advance() call for one (as `satdem run` steps) and in chunks for the other")
    a = ap.parse_args()
    sets = a.set if a.set is not None else DEFAULT_SETS
    if a.paired:
        return paired(a, sets)
    cli_us, py_us, py_perf_us, base_us = [], [], [], []
    cli_cpu, py_cpu = [], []
    steps = None
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(a.runs):
            out_c = pathlib.Path(tmp) / f"cli{k}"
            cmd = [a.binary, "run", a.scenario, "--out", str(out_c), "-q", "-j1"]
            for s in sets:
                cmd += ["--set", s]
            subprocess.run(cmd, check=True, env=dict(os.environ, OMP_NUM_THREADS="1"))
            t = json.loads((out_c / "timing.json").read_text())
            n = json.loads((out_c / "summary.json").read_text())["steps"]
            cli_us.append(1e6 * t["loop_wall_time_s"] / n)
            cli_cpu.append(1e6 * t["loop_cpu_time_s"] / n)
            if a.baseline:
                out_b = pathlib.Path(tmp) / f"base{k}"
                subprocess.run([a.baseline] + cmd[1:4] + [str(out_b)] + cmd[5:], check=True,
                               env=dict(os.environ, OMP_NUM_THREADS="1"))
                t = json.loads((out_b / "timing.json").read_text())
                base_us.append(1e6 * t["loop_wall_time_s"] / n)

            out_p = pathlib.Path(tmp) / f"py{k}"
            run = satdem.Run(a.scenario, out=out_p, set={s.split("=", 1)[0]: value(s.split("=", 1)[1]) for s in sets},
                             threads=1)
            t0 = time.perf_counter()
            while not run.finished:
                run.advance(a.chunk)
            elapsed = time.perf_counter() - t0
            t = json.loads((out_p / "timing.json").read_text())
            if (out_p / "summary.json").read_bytes() != (out_c / "summary.json").read_bytes():
                sys.exit("python_overhead: the two runs differ (summary.json)")
            steps = run.step
            py_us.append(1e6 * t["loop_wall_time_s"] / steps)
            py_cpu.append(1e6 * t["loop_cpu_time_s"] / steps)
            py_perf_us.append(1e6 * elapsed / steps)
            print(f"run {k + 1}: {steps} steps; CPU: CLI {cli_cpu[-1]:.1f} us/step, Python {py_cpu[-1]:.1f} us/step; "
                  f"wall: CLI {cli_us[-1]:.1f} us/step, Python {py_us[-1]:.1f} us/step "
                  f"(perf_counter {py_perf_us[-1]:.1f})" + (f", baseline CLI {base_us[-1]:.1f}" if base_us else ""),
                  flush=True)
    # the cost of one call from Python with no step in it (GIL released and taken back, the
    # signal check): the overhead a chunk adds, whatever the load on the machine
    run = satdem.Run(a.scenario, set={s.split("=", 1)[0]: value(s.split("=", 1)[1]) for s in sets}, threads=1)
    calls = 20000
    t0 = time.perf_counter()
    for _ in range(calls):
        run.advance(0)
    call_us = 1e6 * (time.perf_counter() - t0) / calls
    c, p, q = statistics.median(cli_us), statistics.median(py_us), statistics.median(py_perf_us)
    print(f"one advance() call without a step: {call_us:.2f} us, {100 * call_us / (a.chunk * c):.4f} % of a chunk of "
          f"{a.chunk} steps at the CLI's median step")
    print(f"median of {a.runs}: CLI {c:.1f} us/step, Python in chunks of {a.chunk} {p:.1f} us/step "
          f"(perf_counter {q:.1f}); Python / CLI = {p / c:.4f} ({100 * (p / c - 1):+.2f} %)")
    ratios = sorted(py / cl for py, cl in zip(py_us, cli_us))
    print(f"per-pair wall-time ratios Python / CLI: {', '.join(f'{r:.3f}' for r in ratios)}; "
          f"median {statistics.median(ratios):.4f}")
    cpu_ratios = sorted(py / cl for py, cl in zip(py_cpu, cli_cpu))
    cc, pc = statistics.median(cli_cpu), statistics.median(py_cpu)
    print(f"CPU time: median CLI {cc:.1f} us/step, Python {pc:.1f} us/step; per-pair ratios Python / CLI: "
          f"{', '.join(f'{r:.3f}' for r in cpu_ratios)}; median {statistics.median(cpu_ratios):.4f} "
          f"({100 * (statistics.median(cpu_ratios) - 1):+.2f} %)")
    if base_us:
        b = statistics.median(base_us)
        print(f"baseline CLI {b:.1f} us/step; CLI / baseline = {c / b:.4f} ({100 * (c / b - 1):+.2f} %)")


def paired(a, sets):
    """Two runs of the same scenario in this process, deterministic, so that their step k costs
    the same: run A advances `a.paired` steps in one call (the CLI's `satdem run` is one call of
    the same Run::advance), then run B the same steps in chunks of `a.chunk`, and again, to the
    end. Each pair of segments runs the same steps a few seconds apart, so the load of a shared
    machine, which moves single runs by +-20 %, cancels in the ratio of the pair; the code is the
    same library, so what the ratio measures is the stepping from Python in chunks."""
    kv = {s.split("=", 1)[0]: value(s.split("=", 1)[1]) for s in sets}
    one, chunked = satdem.Run(a.scenario, set=kv, threads=1), satdem.Run(a.scenario, set=kv, threads=1)
    # CPU time of the process (one thread): it leaves out the time other programs held the core
    clock = time.process_time
    t_one, t_chunked, ratios = 0.0, 0.0, []
    while not one.finished:
        t0 = clock()
        done = one.advance(a.paired)
        t1 = clock()
        left = done
        while left > 0:
            left -= chunked.advance(min(a.chunk, left))
        t2 = clock()
        if done == a.paired:  # whole segments only (the last one is shorter)
            t_one += t1 - t0
            t_chunked += t2 - t1
            ratios.append((t2 - t1) / (t1 - t0))
    assert chunked.step == one.step and chunked.summary() == one.summary(), "the two runs differ"
    print(f"CPU time, {len(ratios)} segments of {a.paired} steps: one call {1e6 * t_one / (len(ratios) * a.paired):.1f} us/step, "
          f"chunks of {a.chunk} {1e6 * t_chunked / (len(ratios) * a.paired):.1f} us/step; "
          f"total ratio chunked / one call = {t_chunked / t_one:.4f} ({100 * (t_chunked / t_one - 1):+.2f} %)")
    print(f"per-segment ratios: median {statistics.median(ratios):.4f}, "
          f"range {min(ratios):.3f}-{max(ratios):.3f}")


if __name__ == "__main__":
    main()

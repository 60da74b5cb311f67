#!/usr/bin/env python3
"""Speed-up of 2 threads over 1, per round, from a CSV of bench/scaling.sh (or compare_yade.sh).

    bench/speedup.py FILE.csv [--min-use 1.8]

A round's speed-up is wall(1 thread) / wall(2 threads) of the same round and sample. On a
machine shared with other work the second core is not always free; the 2-thread run's CPU time
over its wall time (its "use", 2.0 when both threads ran all the time) tells whether it was.
The 1-thread run's use (below 1 when it waited for a core) is printed too. Prints every round,
then the median over all rounds and over the "free" rounds: 2-thread use at least --min-use
(default 1.8) and 1-thread use at least 0.95.
"""
import csv
import statistics
import sys

args = sys.argv[1:]
min_use = 1.8
if "--min-use" in args:
    i = args.index("--min-use")
    min_use = float(args[i + 1])
    del args[i:i + 2]
if len(args) != 1:
    sys.exit(__doc__)
rows = list(csv.DictReader(open(args[0])))
key = lambda r: (r["run"], r["scale"], r.get("engine", "satdem"), r["law"])
one = {key(r): r for r in rows if r["threads"] == "1"}
groups = {}
for r in rows:
    if r["threads"] != "2" or key(r) not in one:
        continue
    a = one[key(r)]
    use = float(r["cpu_us_per_step"]) / float(r["us_per_step"])
    use1 = float(a["cpu_us_per_step"]) / float(a["us_per_step"])
    s = float(a["us_per_step"]) / float(r["us_per_step"])
    g = (r["scale"], r.get("engine", "satdem"), r["law"])
    groups.setdefault(g, []).append((s, use >= min_use and use1 >= 0.95))
    print(f"round {r['run']:>2} scale {r['scale']} {g[1]} {g[2]}: 1T {float(a['us_per_step']):10.1f} us (use {use1:.2f}), "
          f"2T {float(r['us_per_step']):10.1f} us (use {use:.2f}), speed-up {s:.2f}x, load1 {r['load1']}")
for g, v in sorted(groups.items()):
    free = [s for s, ok in v if ok]
    line = f"scale {g[0]} {g[1]} {g[2]}: median speed-up {statistics.median(s for s, _ in v):.2f}x over {len(v)} rounds"
    if free:
        line += (f"; {statistics.median(free):.2f}x (min {min(free):.2f}, max {max(free):.2f}) over the "
                 f"{len(free)} free rounds")
    else:
        line += "; no free round"
    print(line)

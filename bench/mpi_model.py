#!/usr/bin/env python3
"""Weak and strong scaling of satdem's decomposed step to 1e3 ranks, on paper.

    python3 bench/mpi_model.py [--per-sphere-ns T] [--extra-per-ghost X] [--ghost-cost G]

A model of one step of an interior rank (26 neighbours) of a cubic grid of ranks, built from
what bench/decomposed.cpp measured on this project's sample (bench/RESULTS.md, "Scaling over MPI
ranks"), and from a published network: InfiniBand EDR (100 Gb/s), taken as 1.5 us per message
and 10 GB/s per rank (the OSU micro-benchmarks report about 1 us and 12 GB/s on EDR; the model
rounds both the unfavourable way). A rank owning n spheres in a cube of edge L = (n / rho)^(1/3)
holds as ghosts the spheres of the shell (L + 2c)^3 - L^3 (c the cut-off), and per step:

    T = t_s n (1 + x g / i + G g / n)            compute: its spheres, the interactions with its
                                                  ghosts evaluated again (x per ghost, against i
                                                  per sphere), the ghosts' own integration (G)
      + 26 alpha + 72 B g / beta                  the halo exchange (position, velocity, spin)
      + R 2 log2(P) alpha                         R global sums (recursive doubling)

Weak scaling: n fixed per rank, efficiency T(1) / T(P), T(1) with no ghosts and no messages.
Strong scaling: N fixed, n = N / P, efficiency T(1) / (P T(P)). The model is of the step; the
partition is cut over the ranks and the set-up, the sample and the checkpoints are held by
slices (docs/PARALLEL.md), so none of them holds the whole sample on one rank. x is what
satdem_mpi_bench counts: the interactions evaluated per step over all ranks less one rank's,
per ghost (0.59 on 2 and 4 ranks since no rank keeps a link or contact between two of its
ghosts; 3.5 before, 2026-12-20).
"""
import argparse
import math

RHO = 1076244 / (0.483 * 0.483 * 0.966)  # spheres per m^3 of the default packing (1e6 sample)
CUTOFF = 0.017508                         # m: satdem run's ghost cut-off with the default radii
BYTES_PER_GHOST = 72                      # position, velocity, spin
INTERACTIONS_PER_SPHERE = 6.0             # links stored once (12 per sphere), before contacts
ALPHA = 1.5e-6                            # s per message
BETA = 10e9                               # B/s per rank
REDUCTIONS = 6                            # global sums per step (walls, guard, signal, motion,
                                          # and observe()'s every few steps, counted at 2)


def step(n, ranks, t_s, extra_per_ghost, ghost_cost, threads_speedup):
    if ranks == 1:
        return t_s * n / threads_speedup, 0.0, 0.0
    edge = (n / RHO) ** (1 / 3)
    ghosts = RHO * ((edge + 2 * CUTOFF) ** 3 - edge ** 3)
    compute = t_s * n * (1 + extra_per_ghost * ghosts / (INTERACTIONS_PER_SPHERE * n)
                         + ghost_cost * ghosts / n) / threads_speedup
    halo = 26 * ALPHA + BYTES_PER_GHOST * ghosts / BETA
    sums = REDUCTIONS * 2 * math.log2(ranks) * ALPHA
    return compute, halo, sums, ghosts


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--per-sphere-ns", type=float, default=240.0,
                    help="one thread's time per owned sphere and step [ns]")
    ap.add_argument("--extra-per-ghost", type=float, default=0.59,
                    help="interactions evaluated again per ghost (measured on 2 and 4 ranks)")
    ap.add_argument("--ghost-cost", type=float, default=0.1,
                    help="a ghost's own per-sphere work against an owned sphere's")
    args = ap.parse_args()
    t_s = 1e-9 * args.per_sphere_ns
    for threads, speedup in ((1, 1.0), (32, 25.0)):
        print(f"\n{threads} thread(s) per rank (thread speed-up {speedup:g})\n")
        print("| scaling | spheres per rank | ranks | ghosts per rank | compute ms | halo ms |"
              " sums ms | efficiency |")
        print("|---|---|---|---|---|---|---|---|")
        for n in (1e5, 1e6):
            base = t_s * n / speedup
            for p in (8, 64, 1000):
                c, h, s, g = step(n, p, t_s, args.extra_per_ghost, args.ghost_cost, speedup)
                print(f"| weak | {n:.0e} | {p} | {g:,.0f} | {1e3 * c:.2f} | {1e3 * h:.3f} |"
                      f" {1e3 * s:.3f} | {base / (c + h + s):.2f} |")
        total = 1e8
        base = t_s * total / speedup
        for p in (8, 64, 1000):
            n = total / p
            c, h, s, g = step(n, p, t_s, args.extra_per_ghost, args.ghost_cost, speedup)
            print(f"| strong, 1e8 | {n:.2e} | {p} | {g:,.0f} | {1e3 * c:.2f} | {1e3 * h:.3f} |"
                  f" {1e3 * s:.3f} | {base / (p * (c + h + s)):.2f} |")


if __name__ == "__main__":
    main()

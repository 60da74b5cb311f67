#!/usr/bin/python3
"""Plots the statistics written by `satdem sample stats FILE --plots DIR`.

Usage: plot_sample.py --stats DIR/sample_stats.json --out DIR

Writes DIR/size_histogram.png (sphere diameters, paper Fig. 8a) and DIR/orientation.png (link
orientations against the isotropic expectation, paper Fig. 7). Each PNG is written to a
temporary file and renamed, so a reader never sees half a file.
"""
import argparse
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def save(fig, path):
    tmp = f"{path}.tmp.{os.getpid()}.png"
    fig.savefig(tmp, dpi=120)
    plt.close(fig)
    os.replace(tmp, path)


def centres(edges):
    return [(a + b) / 2 for a, b in zip(edges[:-1], edges[1:])]


def size_histogram(st, out):
    h = st["histograms"]["diameter_m"]
    edges_mm = [e * 1e3 for e in h["edges"]]
    widths = [b - a for a, b in zip(edges_mm[:-1], edges_mm[1:])]
    n = st["spheres"]
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.bar(edges_mm[:-1], h["counts"], width=widths, align="edge", color="0.6", edgecolor="k",
           label="sample")
    ax.axhline(n / len(h["counts"]), color="C3", ls="--", label="uniform radii (expected)")
    ax.set_xlabel("sphere diameter [mm]")
    ax.set_ylabel("number of spheres")
    ax.set_title(f"Size distribution, {n} spheres, compacity {st['compacity']:.3f}")
    ax.set_ylim(0, 1.3 * max(max(h["counts"]), 1))
    ax.legend(loc="upper center", ncol=2)
    fig.tight_layout()
    save(fig, out)


def orientation(st, out):
    polar = st["histograms"]["polar_deg"]
    azimuth = st["histograms"]["azimuth_deg"]
    links = st["links"]
    fig, (a, b, c) = plt.subplots(1, 3, figsize=(15, 4.3))

    x = centres(polar["edges"])
    w = polar["edges"][1] - polar["edges"][0]
    a.bar(x, polar["counts"], width=w, color="0.6", edgecolor="k", label="links")
    a.plot(x, polar["expected"], "o-", color="C3", label="isotropic expectation")
    a.set_xlabel("polar angle of the link from the z axis [deg]")
    a.set_ylabel("number of links")
    a.legend()

    # Cumulative distribution (paper Fig. 7): fraction of links within theta of the z axis.
    cum, total = [0.0], sum(polar["counts"]) or 1
    for k in polar["counts"]:
        cum.append(cum[-1] + k / total)
    theta = polar["edges"]
    iso = [1 - math.cos(math.radians(t)) for t in theta]
    b.plot(theta, cum, "k-", lw=2, label="links")
    b.plot(theta, iso, "--", color="C3", label="isotropic: 1 - cos(theta)")
    b.set_xlabel("polar angle theta from the z axis [deg]")
    b.set_ylabel("cumulative fraction of links")
    b.set_title(f"KS distance {st['polar_ks_distance']:.4f}")
    b.legend()

    x = centres(azimuth["edges"])
    w = azimuth["edges"][1] - azimuth["edges"][0]
    c.bar(x, azimuth["counts"], width=w, color="0.6", edgecolor="k", label="links")
    c.plot(x, azimuth["expected"], "o-", color="C3", label="isotropic expectation")
    c.set_xlabel("azimuth of the link about z [deg]")
    c.set_ylabel("number of links")
    c.set_ylim(0, 1.3 * max(max(azimuth["counts"]), 1))
    c.legend(loc="upper center", ncol=2)

    fig.suptitle(
        f"Link orientations: {links} links, {st['links_per_sphere']:.2f} per sphere, "
        f"I_r = {st['interaction_radius']:.3f}, fabric anisotropy {st['anisotropy']:.4f} "
        f"(noise level {st['anisotropy_random_level']:.4f})")
    fig.tight_layout()
    save(fig, out)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--stats", required=True, help="sample_stats.json from satdem sample stats")
    p.add_argument("--out", required=True, help="folder for the PNGs")
    args = p.parse_args()
    try:
        with open(args.stats) as f:
            st = json.load(f)
    except (OSError, ValueError) as e:
        sys.exit(f"plot_sample.py: {args.stats}: {e}")
    size_histogram(st, os.path.join(args.out, "size_histogram.png"))
    orientation(st, os.path.join(args.out, "orientation.png"))


if __name__ == "__main__":
    main()

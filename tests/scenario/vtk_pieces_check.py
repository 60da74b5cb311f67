#!/usr/bin/env python3
"""The VTK files of a run on several MPI ranks hold what the one-rank run's hold.

    vtk_pieces_check.py ONE_RANK_DIR N_RANK_DIR RANKS

For every step of the one-rank series (spheres.pvd, links.pvd): the N-rank series names a
.pvtp at the same time; the .pvtp is a parallel PolyData file with RANKS pieces that exist, and
declares every array its pieces carry; the pieces together hold every sphere exactly once (by
its "id"), with the same position and the same values of every array, as text, as the one-rank
file; and the links' pieces hold the same links (the positions of their two ends and their cell
values), each once. Only the standard library: the files are read as XML.
"""
import os
import sys
import xml.etree.ElementTree as ET


def fail(msg):
    print("FAIL: " + msg)
    sys.exit(1)


def series(folder, name):
    root = ET.parse(os.path.join(folder, name)).getroot()
    return [(d.get("timestep"), d.get("file")) for d in root.iter("DataSet")]


def arrays(piece, tag):
    """name -> list of the text values (one string per tuple) of the arrays under tag."""
    out = {}
    node = piece.find(tag)
    if node is None:
        return out
    for a in node.findall("DataArray"):
        comps = int(a.get("NumberOfComponents", "1"))
        words = a.text.split()
        out[a.get("Name")] = [" ".join(words[i:i + comps]) for i in range(0, len(words), comps)]
    return out


def read_vtp(path):
    piece = ET.parse(path).getroot().find("PolyData/Piece")
    points = arrays(piece, "Points")
    pts = next(iter(points.values())) if points else []
    return piece, pts


def spheres(path):
    piece, pts = read_vtp(path)
    data = arrays(piece, "PointData")
    ids = data["id"]
    rows = {}
    for i, sid in enumerate(ids):
        if sid in rows:
            fail(f"{path}: sphere {sid} twice")
        rows[sid] = (pts[i],) + tuple(data[k][i] for k in sorted(data))
    return rows, sorted(data)


def links(path):
    piece, pts = read_vtp(path)
    data = arrays(piece, "CellData")
    conn = piece.find("Lines/DataArray[@Name='connectivity']").text.split()
    rows = []
    for k in range(len(conn) // 2):
        a, b = pts[int(conn[2 * k])], pts[int(conn[2 * k + 1])]
        rows.append((a, b) + tuple(data[name][k] for name in sorted(data)))
    return rows


def pieces(folder, pvtp, ranks, point_names=None):
    root = ET.parse(os.path.join(folder, pvtp)).getroot()
    if root.get("type") != "PPolyData":
        fail(f"{pvtp}: not a parallel PolyData file")
    names = [p.get("Source") for p in root.iter("Piece")]
    if len(names) != ranks:
        fail(f"{pvtp}: {len(names)} pieces, expected {ranks}")
    for n in names:
        if not os.path.isfile(os.path.join(folder, n)):
            fail(f"{pvtp}: piece {n} is missing")
    declared = sorted(a.get("Name") for a in root.iter("PDataArray") if a.get("Name"))
    if point_names is not None and declared != point_names:
        fail(f"{pvtp}: declares {declared}, the pieces hold {point_names}")
    return [os.path.join(folder, n) for n in names]


def main():
    one, many, ranks = sys.argv[1], sys.argv[2], int(sys.argv[3])
    # the VTK steps a run must have written (a sample-only run writes one)
    least = int(sys.argv[4]) if len(sys.argv) > 4 else 2
    s1, sn = series(one, "spheres.pvd"), series(many, "spheres.pvd")
    if len(s1) < least or [t for t, _ in s1] != [t for t, _ in sn]:
        fail(f"spheres.pvd: times {[t for t, _ in sn]} against {[t for t, _ in s1]}")
    for (t, f1), (_, fn) in zip(s1, sn):
        ref, names = spheres(os.path.join(one, f1))
        got = {}
        for path in pieces(many, fn, ranks, names):
            rows, _ = spheres(path)
            for sid, row in rows.items():
                if sid in got:
                    fail(f"{fn}: sphere {sid} in two pieces")
                got[sid] = row
        if got != ref:
            missing = set(ref) - set(got)
            differ = [k for k in ref if k in got and got[k] != ref[k]]
            fail(f"{fn} (t = {t}): {len(missing)} spheres missing, {len(differ)} differ")
    l1, ln = series(one, "links.pvd"), series(many, "links.pvd")
    if [t for t, _ in l1] != [t for t, _ in ln]:
        fail("links.pvd: other times")
    for (t, f1), (_, fn) in zip(l1, ln):
        ref = sorted(links(os.path.join(one, f1)))
        got = sorted(row for path in pieces(many, fn, ranks) for row in links(path))
        if got != ref:
            fail(f"{fn} (t = {t}): {len(got)} links against {len(ref)}, or other values")
    print(f"ok: {len(s1)} VTK steps on {ranks} ranks hold the one-rank run's spheres and links")


if __name__ == "__main__":
    main()

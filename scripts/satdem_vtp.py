"""Reads the spheres' VTK files that satdem writes (spheres_NNNNNNNNN.vtp, ASCII PolyData; on
several MPI ranks spheres_NNNNNNNNN.pvtp joining one piece per rank), for the plot scripts beside
this file (plot_campaign.py, plot_impact.py)."""
import os
import re
import xml.etree.ElementTree as ET

_ONE = re.compile(r"^spheres_\d{9}\.vtp$")
_JOINED = re.compile(r"^spheres_\d{9}\.pvtp$")


def _read_piece(path, xyz, fields):
    root = ET.parse(path).getroot()
    pts = [float(v) for v in root.find(".//Points/DataArray").text.split()]
    xyz.extend(zip(pts[0::3], pts[1::3], pts[2::3]))
    for a in root.findall(".//PointData/DataArray"):
        v = [float(x) for x in a.text.split()]
        n = int(a.get("NumberOfComponents") or 1)
        fields.setdefault(a.get("Name"), []).extend(
            v if n == 1 else list(zip(*[v[k::n] for k in range(n)])))


def last_spheres(run_dir):
    """(points, fields) of the spheres at the last VTK step in run_dir, or None: points as
    (x, y, z), a field as a list of numbers or of tuples (vectors). A step written by several
    ranks is read whole, its pieces one after the other."""
    if not os.path.isdir(run_dir):
        return None
    names = os.listdir(run_dir)
    joined = sorted(f for f in names if _JOINED.match(f))
    single = sorted(f for f in names if _ONE.match(f))
    last = max(joined + single, key=lambda f: f.split(".")[0]) if joined + single else None
    if last is None:
        return None
    xyz, fields = [], {}
    if last.endswith(".pvtp"):
        root = ET.parse(os.path.join(run_dir, last)).getroot()
        for piece in root.iter("Piece"):
            _read_piece(os.path.join(run_dir, piece.get("Source")), xyz, fields)
    else:
        _read_piece(os.path.join(run_dir, last), xyz, fields)
    return xyz, fields

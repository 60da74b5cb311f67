"""Reads the spheres' VTK files that satdem writes (spheres_NNNNNNNNN.vtp, ASCII PolyData), for
the plot scripts beside this file (plot_campaign.py, plot_impact.py)."""
import os
import xml.etree.ElementTree as ET


def last_spheres(run_dir):
    """(points, fields) of the last spheres_*.vtp in run_dir, or None: points as (x, y, z), a
    field as a list of numbers or of tuples (vectors)."""
    if not os.path.isdir(run_dir):
        return None
    files = sorted(f for f in os.listdir(run_dir) if f.startswith("spheres_") and f.endswith(".vtp"))
    if not files:
        return None
    root = ET.parse(os.path.join(run_dir, files[-1])).getroot()
    pts = [float(v) for v in root.find(".//Points/DataArray").text.split()]
    xyz = list(zip(pts[0::3], pts[1::3], pts[2::3]))
    fields = {}
    for a in root.findall(".//PointData/DataArray"):
        v = [float(x) for x in a.text.split()]
        n = int(a.get("NumberOfComponents") or 1)
        fields[a.get("Name")] = v if n == 1 else list(zip(*[v[k::n] for k in range(n)]))
    return xyz, fields

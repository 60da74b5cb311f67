"""What the campaign's plot scripts share: a run's history, the targets file, a target's band.

Imported by scripts/plot_campaign.py (the figures of one `satdem reproduce`) and
scripts/compare_campaigns.py (two campaigns side by side); Debian's python3 with matplotlib.
"""
import csv
import os

try:
    import tomllib
except ImportError:  # Python < 3.11
    tomllib = None

COLORS = {0: "tab:red", 44: "tab:orange", 78: "tab:green", 93: "tab:cyan", 100: "tab:blue"}


def load_targets(path):
    """The targets file as a dict ({} without tomllib or the file)."""
    if tomllib and os.path.exists(path):
        with open(path, "rb") as f:
            return tomllib.load(f)
    return {}


def history(campaign, run):
    """CAMPAIGN/runs/RUN/history.csv as columns (floats where they parse), or None."""
    path = os.path.join(campaign, "runs", run, "history.csv")
    if not os.path.exists(path):
        return None
    with open(path) as f:
        rows = list(csv.DictReader(f))
    if not rows:
        return None
    cols = {}
    for key in rows[0]:
        try:
            cols[key] = [float(r[key]) for r in rows]
        except ValueError:
            cols[key] = [r[key] for r in rows]
    return cols


def target(targets, section, key):
    t = targets.get(section, {}).get(key)
    return t if isinstance(t, dict) else None


def band(ax, t, label=None, shade="0.85", ls="--"):
    """A target value with its tolerance as a shaded band."""
    if not t or "value" not in t:
        return
    v = t["value"]
    tol = t.get("rel_tol", 0) * abs(v) + t.get("abs_tol", 0)
    ax.axhspan(v - tol, v + tol, color=shade, zorder=0)
    ax.axhline(v, color="k", ls=ls, lw=1, label=label)

"""The Python module against the CLI: same bytes, views without copy, errors, checkpoints."""
import csv
import json
import math
import pathlib

import numpy as np
import pytest

import satdem

# a saturated triaxial test on a small sample, short: the law with damage, walls under servo
# control and the hydrostatic -> deviatoric switch, in a few seconds
TRIAXIAL = {
    "sample.size_m": [0.03, 0.03, 0.06],
    "sample.compacity": 0.55,
    "material.saturation": 0.5,
    "test.confining_pressure_MPa": 50,
    "test.max_axial_strain": 0.004,
    "output.history_every": 20,
}
ROOT = pathlib.Path(__file__).resolve().parents[2]
TRIAXIAL_FILE = ROOT / "scenarios" / "triaxial.toml"


def sets(d):
    out = []
    for k, v in d.items():
        if isinstance(v, list):
            v = "[" + ", ".join(map(str, v)) + "]"
        out += ["--set", f"{k}={v}"]
    return out


def test_chunks_are_bitwise_identical_to_the_cli(tmp_path, cli, short_scenario):
    cli("run", short_scenario, "--out", tmp_path / "cli", "-q", "-j1")
    run = satdem.Run(str(short_scenario), out=tmp_path / "py", threads=1)
    chunks = 0
    while not run.finished:
        run.advance(100)
        chunks += 1
    assert chunks > 3  # it did step in several chunks
    # the same files (timing.json too, whose wall times differ), and the same bytes
    assert sorted(p.name for p in (tmp_path / "py").iterdir()) == sorted(p.name for p in (tmp_path / "cli").iterdir())
    for name in ("history.csv", "summary.json", "sample.satdem", "spheres.pvd"):
        assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes(), name
    # the API gives what the files hold
    assert run.summary() == json.loads((tmp_path / "cli" / "summary.json").read_text())
    with open(tmp_path / "cli" / "history.csv") as f:
        rows = list(csv.DictReader(f))
    h = run.history()
    assert list(h.keys()) == list(rows[0].keys())
    assert len(h["step"]) == len(rows)
    six_digits = {"kinetic_energy_J", "unbalanced_force_ratio"}
    for name, values in h.items():
        for i, text in enumerate(r[name] for r in rows):
            v = values[i]
            if isinstance(v, str):
                assert v == text
            elif values.dtype.kind == "i":
                assert str(v) == text, (name, i)
            else:
                # the in-memory value prints to history.csv's text (9 or 6 significant digits)
                assert format(v, ".6g" if name in six_digits else ".9g") == text, (name, i)


def test_triaxial_with_sets_matches_the_cli(tmp_path, cli):
    cli("run", TRIAXIAL_FILE, "--out", tmp_path / "cli", "-q", "-j1", *sets(TRIAXIAL))
    run = satdem.Run(TRIAXIAL_FILE, out=tmp_path / "py", set=TRIAXIAL, threads=1)
    summary = None
    while not run.finished:
        run.advance(250)
    summary = run.run()  # already at the end: returns the summary, steps no more
    for name in ("history.csv", "summary.json"):
        assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes(), name
    assert summary["status"] == "completed"
    assert summary == json.loads((tmp_path / "cli" / "summary.json").read_text())


def test_no_files_when_out_is_none(tmp_path, monkeypatch, short_scenario):
    monkeypatch.chdir(tmp_path)
    monkeypatch.delenv("SATDEM_SAMPLE_CACHE", raising=False)  # a relative cache would be here
    run = satdem.Run(str(short_scenario))
    s = run.run()
    assert s["status"] == "completed" and run.finished
    assert list(tmp_path.iterdir()) == []


def test_views_are_views(short_scenario):
    run = satdem.Run(short_scenario.read_text(), set={"output.history_every": 10})
    p = run.particles
    pos, vel = p["positions"], p["velocities"]
    n = len(p["radii"])
    assert pos.shape == (n, 3) and vel.shape == (n, 3) and p["saturation"].shape == (n,)
    assert not pos.flags.owndata and not pos.flags.writeable
    before = pos.copy()
    # the same memory each time it is asked for
    assert run.particles["positions"].__array_interface__["data"][0] == pos.__array_interface__["data"][0]
    run.advance(50)
    assert run.step == 50 and run.time > 0
    assert not np.array_equal(before, pos)  # the view saw the spheres move, without asking again
    assert np.array_equal(pos, run.particles["positions"])
    links = run.links
    m = len(links["damage"])
    assert m > 0 and links["indices"].shape == (m, 2) and links["broken"].dtype == bool
    assert np.all(links["indices"][:, 0] < links["indices"][:, 1])
    assert links["normal_stress"].shape == (m,) and links["shear_stress"].shape == (m,)
    assert np.all(links["shear_stress"] >= 0)


def test_history_and_summary_while_running(short_scenario):
    run = satdem.Run(str(short_scenario))
    assert run.history()["step"].tolist() == []
    run.advance(45)
    h = run.history()
    assert h["step"].tolist() == [0, 20, 40]  # output.history_every = 20
    assert h["phase"].dtype.kind == "U"
    assert run.summary()["status"] == "running"


def test_errors(tmp_path, cli, short_scenario):
    assert issubclass(satdem.Error, ValueError)
    bad = {"material.saturation": 1.5}
    r = cli("run", short_scenario, "--out", tmp_path / "x", *sets(bad), check=False)
    assert r.returncode == 2
    with pytest.raises(satdem.Error) as e:
        satdem.Run(str(short_scenario), set=bad)
    assert r.stderr.strip() == f"satdem: error: {e.value}"
    with pytest.raises(satdem.Error, match="does not exist"):
        satdem.Run("no_such_file.toml")
    with pytest.raises(satdem.Error, match="not_a_key"):
        satdem.Run('[test]\ntype = "oedometric"\nnot_a_key = 1\n')
    with pytest.raises(satdem.Error):
        satdem.Run(str(short_scenario)).set_confining_pressure(10)  # an oedometric test
    with pytest.raises(satdem.Error, match="S_r"):
        satdem.link_response(1.2, [0.0], [0.0])


def test_checkpoint_resume_round_trip(tmp_path, short_scenario):
    whole = satdem.Run(str(short_scenario), out=tmp_path / "whole")
    whole.run()
    part = satdem.Run(str(short_scenario), out=tmp_path / "part")
    part.advance(130)
    part.checkpoint(tmp_path / "state.satdem-ckpt")
    del part
    resumed = satdem.Run.resume(tmp_path / "state.satdem-ckpt", out=tmp_path / "resumed")
    assert resumed.step == 130 and not resumed.finished
    resumed.run()
    for name in ("history.csv", "summary.json"):
        a = (tmp_path / "whole" / name).read_text()
        b = (tmp_path / "resumed" / name).read_text()
        if name == "summary.json":
            a, b = json.loads(a), json.loads(b)
        assert a == b, name
    # the collections of the resumed folder name the first segment's VTK files in part/, where
    # they stay, and the resumed segment's own: every entry is a file, read from resumed/
    import re
    for pvd in ("spheres.pvd", "links.pvd"):
        files = re.findall(r'file="([^"]+)"', (tmp_path / "resumed" / pvd).read_text())
        assert any(f.startswith("../part/") for f in files), (pvd, files)
        assert all((tmp_path / "resumed" / f).is_file() for f in files), (pvd, files)
    with pytest.raises(satdem.Error, match="not a satdem checkpoint|no such|cannot"):
        (tmp_path / "junk").write_bytes(b"junk" * 20)
        satdem.Run.resume(tmp_path / "junk")


def test_confining_pressure_changes_mid_run():
    run = satdem.Run(TRIAXIAL_FILE, set=TRIAXIAL)
    while run.history()["phase"].tolist()[-1:] != ["deviatoric"]:
        run.advance(50)
    run.set_confining_pressure(80)
    run.run()
    h = run.history()
    lateral = 0.5 * (h["stress_x_MPa"] + h["stress_y_MPa"])
    # the servo follows the new pressure: the last rows' lateral stress is at 80 MPa, not 50
    assert lateral[-1] == pytest.approx(80, rel=0.05)
    assert run.summary()["changed_during_run"][0]["set"].startswith("test.confining_pressure_MPa=80")


def test_link_response_matches_the_cli(tmp_path, cli):
    eps_n = np.concatenate([np.linspace(0, 3e-4, 40), np.linspace(3e-4, -4e-3, 60)])
    eps_s = np.linspace(0, 1e-3, len(eps_n))
    path = tmp_path / "path.csv"
    path.write_text("eps_n,eps_s\n" + "".join(f"{a!r},{b!r}\n" for a, b in zip(eps_n, eps_s)))
    cli("link", "--sr", 0.44, "--path", path, "--out", tmp_path / "curve.csv")
    with open(tmp_path / "curve.csv") as f:
        rows = list(csv.DictReader(f))
    r = satdem.link_response(0.44, eps_n, eps_s)
    assert list(r.keys()) == list(rows[0].keys())
    for name, values in r.items():
        assert len(values) == len(rows)
        for v, row in zip(values, rows):
            # the CLI writes 10 significant digits (and 0 for -0)
            assert float(row[name]) == pytest.approx(v, rel=1e-9, abs=1e-300), name
    with pytest.raises(satdem.Error):
        satdem.link_response(0.5, [0.0, 1.0], [0.0])


def test_keys():
    keys = satdem.keys()
    by_name = {k["key"]: k for k in keys}
    sr = by_name["material.saturation"]
    assert sr["range"] == (0.0, 1.0) and sr["default"] == "0"
    assert "triaxial" in by_name["test.type"]["range"]
    assert all({"key", "type", "unit", "default", "range"} <= set(k) for k in keys)
    assert by_name["test.confining_pressure_MPa"]["unit"] == "MPa"
    assert math.isinf(by_name["test.confining_pressure_MPa"]["range"][1])

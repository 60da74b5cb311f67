#!/usr/bin/env python3
"""A triaxial test at S_r = 0.5, stepped from Python: hydrostatic compression to 50 MPa, then
axial loading; at 1 % axial strain the confining pressure goes up to 100 MPa; q against the
axial strain of the deviatoric phase, into a PNG (matplotlib).

    PYTHONPATH=build/python /usr/bin/python3 examples/triaxial_sr05.py [out.png]

On the default sample of the paper (70 x 70 x 140 mm, 3,237 spheres) and to 3 % axial strain, it
takes 20 s to a minute on one core. For a quicker look, add
"sample.size_m": [0.03, 0.03, 0.06] and "sample.compacity": 0.55 to SETTINGS (400 spheres).
"""
import pathlib
import sys
import time

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import satdem  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[1]
SETTINGS = {
    "material.saturation": 0.5,
    "test.confining_pressure_MPa": 50,
    "test.max_axial_strain": 0.03,
    "output.history_every": 50,
}
RAISE_AT_STRAIN = 0.01  # deviatoric axial strain at which the confinement changes
NEW_PRESSURE_MPA = 100


def main(png):
    t0 = time.time()
    run = satdem.Run(ROOT / "scenarios" / "triaxial.toml", set=SETTINGS, threads=1)
    raised_at = None
    while not run.finished:
        run.advance(100)
        h = run.history()
        if raised_at is None and len(h["step"]) and h["phase"][-1] == "deviatoric" \
                and h["deviatoric_axial_strain"][-1] >= RAISE_AT_STRAIN:
            run.set_confining_pressure(NEW_PRESSURE_MPA)
            raised_at = h["deviatoric_axial_strain"][-1]
            print(f"step {run.step}: confining pressure {SETTINGS['test.confining_pressure_MPa']} -> "
                  f"{NEW_PRESSURE_MPA} MPa at axial strain {raised_at:.4f}")
    h = run.history()
    s = run.summary()
    dev = h["phase"] == "deviatoric"
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(100 * h["deviatoric_axial_strain"][dev], h["deviatoric_stress_MPa"][dev], "-", lw=1.5)
    if raised_at is not None:
        ax.axvline(100 * raised_at, color="grey", ls="--", lw=1)
        ax.annotate(f"P_c {SETTINGS['test.confining_pressure_MPa']} -> {NEW_PRESSURE_MPA} MPa",
                    (100 * raised_at, 0.05 * max(h["deviatoric_stress_MPa"][dev])), rotation=90,
                    va="bottom", ha="right", fontsize=8, color="grey")
    ax.set_xlabel("axial strain of the deviatoric phase [%]")
    ax.set_ylabel("q = sigma_axial - sigma_lateral [MPa]")
    ax.set_title(f"triaxial, S_r = {SETTINGS['material.saturation']}, {s['spheres']} spheres")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(png, dpi=120)
    print(f"{s['status']} after {s['steps']} steps ({time.time() - t0:.0f} s): peak q "
          f"{s['peak_deviatoric_stress_MPa']:.1f} MPa; plot in {png}")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "triaxial_sr05.png")

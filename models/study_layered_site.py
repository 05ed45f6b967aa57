"""A layered site against the homogeneous one: ground velocity at 2, 8 and 16 m, and the dispersion curve.

The default pass-by (T2000 bogie at 10 m/s over the 1 mm x 5 mm step) is
simulated once; its sleeper forces then go into two soils: the homogeneous
Haeren soil of the paper (``haeren_soil.toml``, the paper's Green's
functions, and the exact halfspace of Lamb's problem) and a 1.5 m soft layer
over it (``soft_layer_soil.toml``, the layered halfspace's exact Green's
function).  Receivers opposite the step at
2, 8 and 16 m from the track.

    python models/study_layered_site.py --out results/layered_site

Prints the peak ground velocity (PPV) table and the layered soil's
fundamental-mode phase velocity at a few frequencies; writes
``layered_site.png`` (velocity at the three receivers, both soils, and the
dispersion curve) and ``layered_site.csv``.
"""
from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from urva_exudyn.scenario import load_scenario  # noqa: E402
from urva_exudyn.passby import simulate  # noqa: E402
from urva_exudyn.files import write_csv  # noqa: E402
from urva_exudyn.job import ground_motion  # noqa: E402
from urva_exudyn.scenario import Receiver  # noqa: E402
from urva_exudyn.soil import load_soil  # noqa: E402
from urva_exudyn.soil.dispersion import dispersion_curves  # noqa: E402

HERE = Path(__file__).resolve().parent
SOILS = {"homogeneous Haeren": "haeren_soil.toml", "1.5 m soft layer over Haeren": "soft_layer_soil.toml"}
DISTANCES_M = (2.0, 8.0, 16.0)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="results/layered_site")
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    scenario = load_scenario(None)
    x = scenario.conditions.step_position_m
    scenario = dataclasses.replace(scenario, receivers=tuple(
        Receiver(f"ground_vel_z_{d:g}m", x, d) for d in DISTANCES_M))
    passby = simulate(scenario)
    exact = dataclasses.replace(scenario, soil_model=dataclasses.replace(scenario.soil_model, green="exact"))
    homogeneous = load_soil(HERE / SOILS["homogeneous Haeren"])
    cases = {"homogeneous Haeren (paper's law)": (scenario, homogeneous),
             "homogeneous Haeren (exact)": (exact, homogeneous),
             "1.5 m soft layer over Haeren": (scenario, load_soil(HERE / SOILS["1.5 m soft layer over Haeren"]))}
    motions, seconds = {}, {}
    for name, (case, soil) in cases.items():
        started = time.perf_counter()
        motions[name] = ground_motion(case, passby, soil=soil)
        seconds[name] = time.perf_counter() - started
    layered = load_soil(HERE / SOILS["1.5 m soft layer over Haeren"])
    f = np.linspace(2.0, 150.0, 75)
    curves = dispersion_curves(layered, f, modes=3)

    print("| soil | Green's function | " + " | ".join(f"PPV {d:g} m (mm/s)" for d in DISTANCES_M)
          + " | soil stage (s) |")
    print("| --- | --- |" + " ---: |" * (len(DISTANCES_M) + 1))
    for name, motion in motions.items():
        ppv = 1e3 * np.abs(motion.velocity_m_s).max(axis=1)
        print(f"| {name} | {motion.model.green.name} | " + " | ".join(f"{v:.3g}" for v in ppv)
              + f" | {seconds[name]:.1f} |")
    a, b = (np.abs(motions[k].velocity_m_s).max(axis=1)
            for k in ("homogeneous Haeren (exact)", "1.5 m soft layer over Haeren"))
    print("| layered / homogeneous (exact) | | " + " | ".join(f"{v:.2f}" for v in b / a) + " | |")
    shown = (5.0, 10.0, 20.0, 40.0, 80.0, 150.0)
    values = dispersion_curves(layered, shown, modes=1).fundamental_m_s
    print("fundamental mode of the layered soil: "
          + ", ".join(f"{fv:g} Hz {cv:.1f} m/s" for fv, cv in zip(shown, values)))

    fig, axes = plt.subplots(1, 4, figsize=(15, 3.6))
    for ax, d, k in zip(axes[:3], DISTANCES_M, range(len(DISTANCES_M))):
        for name, motion in motions.items():
            ax.plot(motion.time_s, 1e3 * motion.velocity_m_s[k], lw=0.8, label=name)
        ax.set_title(f"ground velocity at {d:g} m")
        ax.set_xlabel("time (s)")
        ax.set_ylabel("velocity (mm/s)")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    for j in range(curves.n_modes):
        axes[3].plot(f, curves.phase_velocity_m_s[:, j], label=f"mode {j}")
    axes[3].axhline(layered.halfspace.c_rayleigh_m_s, color="grey", ls=":", label="Haeren Cr (eq. 13)")
    axes[3].set_title("dispersion of the layered soil")
    axes[3].set_xlabel("frequency (Hz)")
    axes[3].set_ylabel("phase velocity (m/s)")
    axes[3].legend(fontsize=7)
    axes[3].grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "layered_site.png", dpi=110)
    plt.close(fig)
    columns = {"time_s": next(iter(motions.values())).time_s}
    for label, motion in zip(("homogeneous_paper", "homogeneous_exact", "layered"), motions.values()):
        for k, d in enumerate(DISTANCES_M):
            columns[f"ground_vel_z_{d:g}m_{label}_m_s"] = motion.velocity_m_s[k]
    write_csv(out / "layered_site.csv", columns)
    print(f"wrote {out / 'layered_site.png'} and {out / 'layered_site.csv'}")


if __name__ == "__main__":
    main()

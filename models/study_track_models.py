"""The track as railway acousticians model it, against the paper's: rail theory, damping kind, decay rate.

Haeren track (paper eq. 2) with its Euler-Bernoulli rail and with a Timoshenko
rail (G = 81 GPa, kappa = 0.4); its viscous dampers and the loss factors that
dissipate the same at 100 Hz; decay rates; Thompson's standard track.  All
receptances from the infinite periodic track (no end reflections), checked
against the finite Exudyn track at a few points:

    python models/study_track_models.py --out benchmarks/figures

Writes ``track_models.png`` and prints the numbers the README quotes.
"""
from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from urva_exudyn.builtin import builtin_path  # noqa: E402
from urva_exudyn.track_decay import track_decay_rate  # noqa: E402
from urva_exudyn.track_receptance import linearise_track, receptance  # noqa: E402
from urva_exudyn.receptance_periodic import periodic_receptance, periodic_static_stiffness_n_per_m  # noqa: E402
from urva_exudyn.track import Rail, load_track  # noqa: E402

REFERENCE_HZ = 100.0


def variants(haeren):
    """The Haeren track with either rail and either damping kind (loss factors matching the dampers at 100 Hz)."""
    section = {k: getattr(haeren.rail, k) for k in ("youngs_modulus_pa", "second_moment_m4", "area_m2",
                                                     "density_kg_m3")}
    timoshenko = Rail(**section, theory="timoshenko", shear_modulus_pa=8.1e10, shear_coefficient=0.4)
    omega = 2 * np.pi * REFERENCE_HZ
    s = haeren.supports[0]
    eta_pad, eta_ballast = s.c_pad_n_s_per_m * omega / s.k_pad_n_per_m, s.c_ballast_n_s_per_m * omega / s.k_ballast_n_per_m
    lossy = dataclasses.replace(s, c_pad_n_s_per_m=0.0, c_ballast_n_s_per_m=0.0, pad_loss_factor=eta_pad,
                                ballast_loss_factor=eta_ballast)
    hysteretic = dataclasses.replace(haeren, supports=(lossy,), default_support=lossy)
    return {
        "Euler-Bernoulli, viscous (the paper)": haeren,
        "Timoshenko, viscous": dataclasses.replace(haeren, rail=timoshenko),
        "Timoshenko, hysteretic": dataclasses.replace(hysteretic, rail=timoshenko),
    }, (eta_pad, eta_ballast)


def validity(f, eb, timoshenko):
    """The lowest frequency where the Euler-Bernoulli receptance is more than 1 dB (and 3 dB) off the Timoshenko one."""
    out = {}
    for position in ("sleeper", "midspan"):
        diff = np.abs(20 * np.log10(np.abs(eb[position] / timoshenko[position])))
        out[position] = [float(f[np.argmax(diff > limit)]) if np.any(diff > limit) else None for limit in (1, 3)]
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="benchmarks/figures")
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    haeren = load_track(builtin_path("haeren_track.toml"))
    tracks, (eta_pad, eta_ballast) = variants(haeren)
    f = np.geomspace(20, 3000, 600)
    curves = {name: {pos: periodic_receptance(t, f, pos).value_m_per_n for pos in ("sleeper", "midspan")}
              for name, t in tracks.items()}
    names = list(tracks)
    print(f"loss factors matching the Haeren dampers at {REFERENCE_HZ:g} Hz: pad {eta_pad:.3f}, ballast {eta_ballast:.3f}")
    print("Euler-Bernoulli rail more than 1 dB / 3 dB off the Timoshenko rail from (Hz):",
          validity(f, curves[names[0]], curves[names[1]]))
    for name, t in tracks.items():
        peaks = periodic_receptance(t, np.geomspace(500, 1500, 800), "midspan").peaks_hz()
        print(f"{name}: pinned-pinned peak {peaks[-1]:.0f} Hz (analytic {t.rail.pinned_pinned_frequency_hz(0.72):.1f}),"
              f" static stiffness {periodic_static_stiffness_n_per_m(t) / 1e6:.1f} MN/m")
    visc, hyst = curves[names[1]]["sleeper"], curves[names[2]]["sleeper"]
    for f_check in (50, 100, 300, 1000, 2000, 3000):
        k = int(np.argmin(np.abs(f - f_check)))
        print(f"  {f[k]:6.0f} Hz above a sleeper: hysteretic/viscous {20 * np.log10(abs(hyst[k] / visc[k])):+.1f} dB")
    # the finite Exudyn track at a few points
    check = np.array([100.0, 500.0, 1500.0, 2500.0])
    for name, t in tracks.items():
        finite = dataclasses.replace(t, elements_per_bay=8 if t.rail.theory == "timoshenko" else 4)
        linear = linearise_track(finite.with_sleeper_count(80), absorbing_ends_m=12.0)
        exudyn = receptance(linear, check, "sleeper").value_m_per_n
        periodic = periodic_receptance(t, check, "sleeper").value_m_per_n
        print(f"{name}: Exudyn - periodic above a sleeper at {check.astype(int).tolist()} Hz:",
              np.round(20 * np.log10(np.abs(exudyn / periodic)), 2).tolist(), "dB")
    decay = {name: track_decay_rate(t, method="periodic") for name, t in tracks.items()}
    print("decay rate (dB/m) by band:", decay[names[0]].band_hz.astype(int).tolist())
    for name, d in decay.items():
        print(f"  {name}: {np.round(d.tdr_db_per_m, 2).tolist()}")

    figure, axes = plt.subplots(1, 3, figsize=(15, 4.6))
    for name, style in zip(names, ("-", "--", ":")):
        axes[0].loglog(f, np.abs(curves[name]["midspan"]), style, label=f"{name}, mid-span")
    axes[0].loglog(f, np.abs(curves[names[0]]["sleeper"]), "-", color="0.6", lw=0.8, label=f"{names[0]}, above a sleeper")
    axes[0].set(xlabel="frequency (Hz)", ylabel="|x/F| (m/N)", title="Haeren track: point receptance (infinite track)")
    axes[0].legend(fontsize=7)
    for name, style in zip(names[1:], ("--", ":")):
        axes[1].loglog(f, np.abs(2j * np.pi * f * curves[name]["sleeper"]), style, label=name)
    axes[1].axvline(REFERENCE_HZ, color="0.6", lw=0.8)
    axes[1].set(xlabel="frequency (Hz)", ylabel="|v/F| (m/(s N))",
                title=f"point mobility: dampers vs loss factors equal at {REFERENCE_HZ:g} Hz")
    axes[1].legend(fontsize=7)
    for name, style in zip(names, ("o-", "s--", "^:")):
        axes[2].loglog(decay[name].centre_hz, decay[name].tdr_db_per_m, style, ms=4, label=name)
    axes[2].set(xlabel="one-third-octave band (Hz)", ylabel="decay rate (dB/m)", title="track decay rate (EN 15461)")
    axes[2].legend(fontsize=7)
    for ax in axes:
        ax.grid(True, which="both", alpha=0.3)
    figure.tight_layout()
    figure.savefig(out / "track_models.png", dpi=110)
    print(f"wrote {out / 'track_models.png'}")

    thompson = load_track(builtin_path("thompson_standard_track.toml"))
    print("Thompson's standard track (periodic): static stiffness above a sleeper "
          f"{periodic_static_stiffness_n_per_m(thompson) / 1e6:.1f} MN/m")
    bands = np.array([100.0, 300.0, 500.0, 1000.0, 2000.0, 3000.0])
    for position in ("sleeper", "midspan"):
        values = np.abs(periodic_receptance(thompson, bands, position).value_m_per_n)
        print(f"  |H| {position} at {bands.astype(int).tolist()} Hz: " + ", ".join(f"{v:.3g}" for v in values) + " m/N")
    d = track_decay_rate(thompson, method="periodic")
    print("  decay rate (dB/m):", dict(zip(d.band_hz.astype(int).tolist(), np.round(d.tdr_db_per_m, 2).tolist())))


if __name__ == "__main__":
    main()

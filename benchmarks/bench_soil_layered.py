"""Cost of the layered ground's Green's function, measured in the same run:

(a) the soil benchmark of bench_soil.py (60 sleepers, 2 receivers at 2 m and 8 m, 1.5 s at 10 kHz,
    f_max 500 Hz, Haeren sleeper mesh 6x49) with the exact homogeneous halfspace (green "exact",
    Lamb) and with layered grounds (the Haeren soil as a profile without layers; a 1.5 m soft layer
    over it): wall time with empty caches (tables, Bessel matrices, the Lamb table) and again with
    them filled, and the ratio to the exact one;
(b) the layered Green's function at every distinct (distance, frequency) pair of that run against a
    plain loop over frequencies: per frequency the kernel on a uniform real wavenumber grid, the
    Boussinesq term subtracted, and J0(k r) summed directly at each distance (no scaled grids, no
    shared Bessel matrix, no table); timed on a few frequencies and scaled to all of them, and
    their agreement;
(c) the tables' wavenumber kernel evaluated in cache-sized chunks (``KERNEL_CHUNK_VALUES``) against
    one pass per table block (as before): wall time and agreement;
(d) the tables' Bessel transform, its real-wavenumber block taken as one real product on the
    kernel's (re, im) pairs (``_real_times_complex``) against numpy's real @ complex, which copies
    the real matrix to complex and takes four times the operations (as before): wall time of the
    tables and agreement.

Run:  .venv/bin/python benchmarks/bench_soil_layered.py [--repeat 2] [--plain-frequencies 6]
"""
from __future__ import annotations

import argparse
import time

import numpy as np
import scipy.special

from bench_soil import N_SLEEPERS, SLEEPER, sleeper_forces
from urva_exudyn.soil import ground_model, haeren_soil, propagate
from urva_exudyn.soil import lamb, layered_green
from urva_exudyn.soil.layered import halfspace_profile, one_layer_profile
from urva_exudyn.soil.layered_stiffness import vertical_flexibility
from urva_exudyn.soil.propagate import _relative_positions, record_spectra, lowpass_taper, TAIL_S
from urva_exudyn.soil.foundation import RectangleMesh

MESH = (6, 49)


def clear_caches() -> None:
    lamb.lamb_table.cache_clear()
    layered_green.TABLES.clear()
    layered_green._design.cache_clear()
    layered_green._bessel_matrix.cache_clear()


def timed(model, t, x, forces, receivers, repeat):
    clear_caches()
    start = time.perf_counter()
    motion = propagate(t, forces, x, model, receivers, subdivisions=MESH, frequency_max_hz=500.0, **SLEEPER)
    cold = time.perf_counter() - start
    warm = []
    for _ in range(repeat):
        start = time.perf_counter()
        propagate(t, forces, x, model, receivers, subdivisions=MESH, frequency_max_hz=500.0, **SLEEPER)
        warm.append(time.perf_counter() - start)
    return motion, cold, float(np.median(warm))


def plain_green(profile, distance_m, frequency_hz):
    """u_z / P at the distances, one frequency: uniform real k grid, Boussinesq subtracted, direct J0 sums."""
    top = profile.media[0]
    g_top = top.shear_modulus_pa * (1 + 1j * top.loss_factor)
    c0 = 1 - top.material().poisson_ratio
    k_s = 2 * np.pi * frequency_hz / profile.min_c_s_m_s
    depth = profile.depths_m[0] if profile.layers else np.inf
    k_max = max(12 * k_s, 12 / depth)                      # truncation error ~1e-3 of the near field
    dk = min(2 * np.pi / (16 * distance_m.max()), 0.01 * k_s)
    k = (np.arange(int(k_max / dk)) + 0.5) * dk
    kernel = g_top * k * vertical_flexibility(k + 0j, 2 * np.pi * frequency_hz, profile) - c0
    u = np.empty(distance_m.size, dtype=complex)
    for start in range(0, distance_m.size, 256):
        r = distance_m[start:start + 256]
        u[start:start + 256] = scipy.special.j0(np.outer(r, k)) @ kernel * dk
    return (c0 / distance_m + u) / (2 * np.pi * g_top)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeat", type=int, default=2)
    parser.add_argument("--plain-frequencies", type=int, default=6)
    args = parser.parse_args()
    soil = haeren_soil()
    t, x_s, forces = sleeper_forces()
    receivers = np.array([[x_s[N_SLEEPERS // 2] + 0.36, 2.0], [x_s[N_SLEEPERS // 2] + 0.36, 8.0]])
    cases = {"exact (Lamb)": ground_model(soil, "exact"),
             "layered: Haeren, no layer": ground_model(halfspace_profile(soil)),
             "layered: 1.5 m at 100 m/s over Haeren": ground_model(one_layer_profile(soil, 1.5, 100.0, 15.0))}
    print(f"(a) {N_SLEEPERS} sleepers, {t.size} samples at 10 kHz, 2 receivers, f_max 500 Hz, mesh "
          f"{MESH[0]}x{MESH[1]}, median of {args.repeat} warm runs")
    print("| soil model | empty caches (s) | ratio | filled caches (s) | ratio | peak v 2 m (m/s) | peak v 8 m (m/s) |")
    print("| --- | ---: | ---: | ---: | ---: | ---: | ---: |")
    base = None
    for name, model in cases.items():
        motion, cold, warm = timed(model, t, x_s, forces, receivers, args.repeat)
        base = base or (cold, warm)
        peak = np.abs(motion.velocity_m_s).max(axis=1)
        print(f"| {name} | {cold:.2f} | {cold / base[0]:.2f} | {warm:.2f} | {warm / base[1]:.2f} | "
              f"{peak[0]:.4e} | {peak[1]:.4e} |", flush=True)

    profile = cases["layered: 1.5 m at 100 m/s over Haeren"].green.profile
    mesh = RectangleMesh(0.24, 2.6, *MESH)
    unique, _ = _relative_positions(receivers, x_s, mesh)
    centres = mesh.centres()
    distance = np.unique(np.round(np.linalg.norm(unique[:, None, :] - centres[None], axis=-1).ravel(), 9))
    r_max = float(distance.max())
    record = record_spectra(forces, t[1] - t[0], r_max / (0.7 * profile.min_c_rayleigh_m_s) + TAIL_S)
    keep = record.frequency_hz[lowpass_taper(record.frequency_hz, 500.0) > 0]
    sample = keep[np.linspace(1, keep.size - 1, args.plain_frequencies).astype(int)]
    green = layered_green.LayeredGreen(profile)
    clear_caches()
    start = time.perf_counter()
    green.prepare(keep, r_max)
    fast = green.point(distance, keep[:, None])
    t_fast = time.perf_counter() - start
    start = time.perf_counter()
    plain = np.array([plain_green(profile, distance, f) for f in sample])
    t_plain = (time.perf_counter() - start) / sample.size * keep.size
    ours = fast[np.searchsorted(keep, sample)]
    scale = np.abs(plain).max(axis=1, keepdims=True)
    error = np.abs(ours - plain).max(axis=1) / scale[:, 0]
    print(f"\n(b) layered Green's function at {distance.size} distinct distances x {keep.size} frequencies "
          f"({distance.size * keep.size:.3g} pairs), 1.5 m soft layer")
    print("| implementation | seconds | ratio |")
    print("| --- | ---: | ---: |")
    print(f"| tables on scaled grids, shared J0 matrices (empty caches) | {t_fast:.2f} | 1.00 |")
    print(f"| plain loop over frequencies (timed on {sample.size}, scaled to {keep.size}) | {t_plain:.0f} | "
          f"{t_plain / t_fast:.0f} |")
    print("largest difference on the sampled frequencies, relative to the largest |u| at that frequency: "
          + ", ".join(f"{f:.0f} Hz {e:.1e}" for f, e in zip(sample, error)))
    chunked_kernel(soil, keep, args.repeat)
    real_transform(soil, keep, args.repeat)


def chunked_kernel(soil, frequency_hz, repeat: int) -> None:
    """(c) the tables' wavenumber kernel in cache-sized chunks against one pass per table block."""
    print(f"\n(c) tables of {frequency_hz.size} frequencies up to 16 m (Bessel matrices made beforehand), "
          f"the kernel in chunks of {layered_green.KERNEL_CHUNK_VALUES} values or in one pass per block; "
          f"median of {repeat}")
    compare_tables(soil, frequency_hz, repeat, "KERNEL_CHUNK_VALUES",
                   (("chunked", layered_green.KERNEL_CHUNK_VALUES), ("one pass", 2**40)))


def real_transform(soil, frequency_hz, repeat: int) -> None:
    """(d) the real Bessel block as one real product on (re, im) pairs against numpy's complex product."""
    print(f"\n(d) tables of {frequency_hz.size} frequencies up to 16 m (Bessel matrices made beforehand), "
          f"the real-wavenumber block of the transform as a real product on (re, im) pairs or as numpy's "
          f"real @ complex; median of {repeat}")
    compare_tables(soil, frequency_hz, repeat, "_real_times_complex",
                   (("real pairs", layered_green._real_times_complex),
                    ("real @ complex", lambda real, x: real @ x)))


def compare_tables(soil, frequency_hz, repeat: int, attribute: str, variants) -> None:
    """Rows of the tables' wall time (median of ``repeat``, empty table cache) with ``layered_green``'s
    ``attribute`` set to each of the two ``variants`` ((label, value) pairs, the project's first), the
    ratio of the second to the first and their largest relative difference, for two profiles."""
    (first, _), (second, _) = variants
    print(f"| profile | {first} (s) | {second} (s) | ratio | largest relative difference |")
    print("| --- | ---: | ---: | ---: | ---: |")
    kept = getattr(layered_green, attribute)
    for thickness, c_s in ((1.5, 100.0), (0.5, 65.0)):
        profile = one_layer_profile(soil, thickness, c_s, 15.0)
        layered_green.LayeredGreen(profile).prepare(frequency_hz, 16.0)        # the Bessel matrices
        times, values = {}, {}
        for label, value in variants:
            setattr(layered_green, attribute, value)
            spent = []
            for _ in range(repeat):
                layered_green.TABLES.clear()
                green = layered_green.LayeredGreen(profile)
                start = time.perf_counter()
                green.prepare(frequency_hz, 16.0)
                spent.append(time.perf_counter() - start)
            times[label] = float(np.median(spent))
            values[label] = green.point(np.array([0.5, 4.0, 15.0])[:, None], frequency_hz[None, :])
        setattr(layered_green, attribute, kept)
        difference = np.abs(values[first] - values[second]).max() / np.abs(values[second]).max()
        print(f"| {thickness} m at {c_s:.0f} m/s over Haeren | {times[first]:.2f} | {times[second]:.2f} | "
              f"{times[second] / times[first]:.2f} | {difference:.1e} |", flush=True)


if __name__ == "__main__":
    main()

"""Propagation from sleeper force histories to receiver time histories."""
import dataclasses

import numpy as np
import pytest

from urva_exudyn.errors import InputError
from urva_exudyn.soil import (GroundModel, PaperGreen, RectangleMesh, foundation_response, haeren_soil,
                              ground_model, propagate, transfer_to_points)
from urva_exudyn.soil.propagate import record_from_spectra, record_spectra

SOIL = haeren_soil()
MESH = (2, 12)      # coarse sleeper mesh keeps the tests fast; valid (eq. 11) up to 100 Hz
FMAX = 100.0
SLEEPER = dict(sleeper_width_m=0.24, sleeper_length_m=2.6)


def test_fourier_round_trip_loses_nothing():
    rng = np.random.default_rng(3)
    forces = 1e4 + 3e3 * rng.standard_normal((3, 1001))     # non-zero start and end values
    record = record_spectra(forces, 1e-3, delay_s=0.2)
    back = record_from_spectra(record.spectra, record.n_fft, forces.shape[1])
    np.testing.assert_allclose(back, forces, rtol=0, atol=1e-10 * np.abs(forces).max())


@pytest.mark.parametrize("transfer_grid", ["record", "response"])
def test_harmonic_steady_state_matches_the_transfer_function(transfer_grid):
    dt, f0, amplitude = 1e-3, 40.0, 1e3
    t = np.arange(2000) * dt
    force = amplitude * np.sin(2 * np.pi * f0 * t) * np.clip(t / 0.2, 0, 1)   # 0.2 s fade-in
    receiver = np.array([[0.0, 5.0]])
    motion = propagate(t, force[None], [0.0], SOIL, receiver, subdivisions=MESH,
                       frequency_max_hz=FMAX, transfer_grid=transfer_grid, **SLEEPER)
    h = transfer_to_points(foundation_response(RectangleMesh(0.24, 2.6, *MESH), SOIL, [f0]),
                           receiver)[0, 0]
    expected = -amplitude * np.abs(h) * np.sin(2 * np.pi * f0 * t + np.angle(h))   # force down, u up
    expected_velocity = (-amplitude * np.abs(h) * 2 * np.pi * f0
                         * np.cos(2 * np.pi * f0 * t + np.angle(h)))
    # after the fade-in, and 0.1 s before the record's end: the zero-phase low-pass taper
    # (80-100 Hz) spreads the record's abrupt end some 20 ms backwards in time
    late = (t > 1.0) & (t < 1.9)
    np.testing.assert_allclose(motion.displacement_m[0, late], expected[late],
                               atol=0.01 * amplitude * np.abs(h))
    np.testing.assert_allclose(motion.velocity_m_s[0, late], expected_velocity[late],
                               atol=0.01 * amplitude * np.abs(h) * 2 * np.pi * f0)


@pytest.mark.parametrize("transfer_grid", ["record", "response"])
def test_static_load_gives_the_static_settlement(transfer_grid):
    t = np.arange(1500) * 1e-3
    force = np.full((1, t.size), 2e4)
    receivers = np.array([[0.0, 2.0], [3.0, 0.0]])
    motion = propagate(t, force, [0.0], SOIL, receivers, subdivisions=MESH, frequency_max_hz=FMAX,
                       transfer_grid=transfer_grid, **SLEEPER)
    h0 = transfer_to_points(foundation_response(RectangleMesh(0.24, 2.6, *MESH), SOIL, [0.0]),
                            receivers)[0].real
    np.testing.assert_allclose(motion.displacement_m, -2e4 * h0[:, None] * np.ones(t.size),
                               rtol=1e-9)
    np.testing.assert_allclose(motion.velocity_m_s, 0.0, atol=1e-12)


def test_causality_nothing_arrives_before_the_p_wave_time():
    dt = 2e-4
    t = np.arange(4000) * dt
    t0, width = 0.3, 0.02
    pulse = np.where(np.abs(t - t0) < width / 2, np.cos(np.pi * (t - t0) / width) ** 2, 0.0) * 1e4
    motion = propagate(t, pulse[None], [0.0], SOIL, [[0.0, 8.0]], subdivisions=MESH,
                       frequency_max_hz=FMAX, **SLEEPER)
    u = motion.displacement_m[0]
    early = t < t0 - width / 2 + 8.0 / SOIL.c_p_m_s - 0.01
    assert np.abs(u[early]).max() < 0.02 * np.abs(u).max()
    # and the peak arrives with the Rayleigh wave (8 m / Cr after the pulse, within 10 ms)
    assert abs(t[np.argmax(np.abs(u))] - (t0 + 8.0 / SOIL.c_rayleigh_m_s)) < 0.01


def test_sleepers_superpose():
    rng = np.random.default_rng(5)
    t = np.arange(600) * 1e-3
    forces = rng.standard_normal((2, t.size)) * 1e3
    receivers = np.array([[0.36, 2.0], [1.8, 8.0], [-0.5, -3.0]])
    both = propagate(t, forces, [0.0, 0.72], SOIL, receivers, subdivisions=MESH,
                     frequency_max_hz=FMAX, **SLEEPER)
    one = propagate(t, forces * [[1], [0]], [0.0, 0.72], SOIL, receivers, subdivisions=MESH,
                    frequency_max_hz=FMAX, **SLEEPER)
    two = propagate(t, forces * [[0], [1]], [0.0, 0.72], SOIL, receivers, subdivisions=MESH,
                    frequency_max_hz=FMAX, **SLEEPER)
    scale = np.abs(both.displacement_m).max()
    np.testing.assert_allclose(both.displacement_m, one.displacement_m + two.displacement_m,
                               atol=1e-12 * scale)
    # the second sleeper alone at x = 0, seen from receivers shifted by -0.72 m: the same signal
    # (to 1e-3: a different geometry gives a different padding, hence a slightly different
    # discrete low-pass taper)
    shifted = propagate(t, forces[1:], [0.0], SOIL, receivers - [0.72, 0.0], subdivisions=MESH,
                        frequency_max_hz=FMAX, **SLEEPER)
    np.testing.assert_allclose(shifted.displacement_m, two.displacement_m, atol=1e-3 * scale)
    # y -> -y symmetry of the sleeper
    mirrored = propagate(t, forces, [0.0, 0.72], SOIL, receivers * [1, -1], subdivisions=MESH,
                         frequency_max_hz=FMAX, **SLEEPER)
    np.testing.assert_allclose(mirrored.displacement_m, both.displacement_m, atol=1e-12 * scale)


@pytest.mark.parametrize("change, match", [
    ("nan", r"sleeper_forces_n\[0, 7\].*NaN"),
    ("irregular", r"time step must be uniform"),
    ("inside", r"receivers_xy_m\[1\].*inside sleeper 1"),
    ("mesh", r"lambda_min/dr"),
    ("shape", r"shape \(n_sleepers, 100\)"),
    ("fmax", r"Nyquist"),
])
def test_bad_input_is_one_clear_error(change, match):
    t = np.arange(100) * 1e-3
    forces = np.ones((2, 100))
    receivers = np.array([[0.0, 2.0], [0.8, 1.0]])
    kwargs = dict(subdivisions=MESH, frequency_max_hz=FMAX, **SLEEPER)
    if change == "nan":
        forces[0, 7] = np.nan
    elif change == "irregular":
        t[50] += 2e-4
    elif change == "mesh":
        kwargs.update(subdivisions=(1, 3), strict_mesh=True)
    elif change == "shape":
        forces = forces[:, :-1]
    elif change == "fmax":
        kwargs.update(frequency_max_hz=600.0)
    if change != "inside":
        receivers = receivers[:1]
    with pytest.raises(InputError, match=match):
        propagate(t, forces, [0.0, 0.72], SOIL, receivers, **kwargs)


def test_surface_map_agrees_with_point_receivers_and_plots(tmp_path):
    from urva_exudyn.soil import surface_map
    from urva_exudyn.soil.plots import animate_surface, plot_surface_snapshot

    dt = 1e-3
    t = np.arange(400) * dt
    forces = np.exp(-0.5 * ((t - 0.1) / 0.005) ** 2)[None, :] * [[1e4], [5e3]]
    x = np.array([-1.0, 0.0, 2.0])
    y = np.array([-4.0, 0.0, 3.0])
    surface = surface_map(t, forces, [0.0, 0.72], SOIL, x, y, n_frames=5,
                          time_window_s=(0.1, 0.2), subdivisions=MESH, frequency_max_hz=FMAX, **SLEEPER)
    assert surface.displacement_m.shape == (5, 3, 3)
    assert np.all(np.isnan(surface.displacement_m[:, 1, 1]))          # (0, 0) lies in sleeper 0
    assert np.isfinite(surface.displacement_m[:, [0, 2], :]).all()
    point = propagate(t, forces, [0.0, 0.72], SOIL, [[2.0, 3.0]], subdivisions=MESH,
                      frequency_max_hz=FMAX, **SLEEPER)
    frames = np.searchsorted(t, surface.time_s)
    # the map cuts the record (different padding), so agreement to the discrete taper's 1e-3
    np.testing.assert_allclose(surface.displacement_m[:, 2, 2], point.displacement_m[0, frames],
                               atol=2e-3 * np.abs(point.displacement_m).max())
    assert plot_surface_snapshot(surface, tmp_path / "s.png").stat().st_size > 1000
    assert animate_surface(surface, tmp_path / "s.gif", fps=5).stat().st_size > 1000


def test_mesh_options_thread_through_propagate():
    # richardson=True is linear: 2 x (twice-finer mesh) - (mesh), with the same padding
    rng = np.random.default_rng(7)
    t = np.arange(300) * 1e-3
    forces = rng.standard_normal((2, t.size)) * 1e3
    receivers = np.array([[0.36, 2.0], [1.8, 8.0]])
    common = dict(frequency_max_hz=FMAX, **SLEEPER)
    rich = propagate(t, forces, [0.0, 0.72], ground_model(SOIL, richardson=True), receivers,
                     subdivisions=MESH, **common)
    coarse = propagate(t, forces, [0.0, 0.72], SOIL, receivers, subdivisions=MESH, **common)
    fine = propagate(t, forces, [0.0, 0.72], SOIL, receivers, subdivisions=(4, 24), **common)
    scale = np.abs(fine.displacement_m).max()
    np.testing.assert_allclose(rich.displacement_m, 2 * fine.displacement_m - coarse.displacement_m,
                               atol=1e-10 * scale)
    # self_term="cell" reaches the subdisk solve (a different, close result)
    cell = propagate(t, forces, [0.0, 0.72], ground_model(SOIL, self_term="cell"), receivers,
                     subdivisions=MESH, **common)
    change = np.abs(cell.displacement_m - coarse.displacement_m).max() / scale
    assert 1e-4 < change < 0.05
    with pytest.raises(InputError, match="richardson"):
        GroundModel(PaperGreen(SOIL), richardson=True, coupling=True)
    with pytest.raises(InputError, match="self_term"):
        ground_model(SOIL, self_term="x")
    with pytest.raises(InputError, match="sleeper_width_m"):
        propagate(t, forces, [0.0, 0.72], SOIL, receivers, subdivisions=MESH, frequency_max_hz=FMAX,
                  sleeper_width_m=-0.24, sleeper_length_m=2.6)


def test_surface_map_equals_propagate_on_all_grid_points():
    # the fast path (one rigid solve, whole-grid dedup, DFT at the frames only) against the
    # straightforward one: propagate on all grid points at once, cut the same way, full irfft
    dt = 1e-3
    t = np.arange(500) * dt
    forces = np.exp(-0.5 * ((t - 0.12) / 0.006) ** 2)[None, :] * [[1e4], [5e3], [2e3]]
    sleepers = [0.0, 0.72, 1.44]
    from urva_exudyn.soil import surface_map

    x = np.linspace(-3.0, 4.0, 8)
    y = np.linspace(-5.0, 5.0, 7)
    surface = surface_map(t, forces, sleepers, GroundModel(PaperGreen(SOIL), block_elements=2**12), x, y,
                          n_frames=9, time_window_s=(0.15, 0.3), subdivisions=MESH,
                          frequency_max_hz=FMAX, points_per_block=10, **SLEEPER)
    gx, gy = np.meshgrid(x, y)
    points = np.column_stack([gx.ravel(), gy.ravel()])
    outside = np.isfinite(surface.displacement_m[0].ravel())
    cut = surface.padding.split("[")[1].split("]")[0].split(",")
    first, last = (int(round(float(v.strip(" s")) / dt)) for v in cut)
    motion = propagate(t[first:last + 1], forces[:, first:last + 1], sleepers, SOIL,
                       points[outside], subdivisions=MESH, frequency_max_hz=FMAX, **SLEEPER)
    frames = np.searchsorted(t, surface.time_s) - first
    for name in ("displacement_m", "velocity_m_s"):
        expected = getattr(motion, name)[:, frames].T
        got = getattr(surface, name).reshape(frames.size, -1)[:, outside]
        np.testing.assert_allclose(got, expected, rtol=0, atol=1e-10 * np.abs(expected).max())


def test_a_second_pass_by_on_the_same_ground_reuses_the_transfer_and_gets_the_same_motion():
    from urva_exudyn.soil.propagate import TRANSFERS

    rng = np.random.default_rng(11)
    t = np.arange(800) * 1e-3
    sleepers = [0.0, 0.6, 1.2]
    receivers = [[0.3, 2.0], [0.3, 6.0]]
    TRANSFERS.clear()
    first = propagate(t, 1e3 * rng.standard_normal((3, t.size)), sleepers, SOIL, receivers, subdivisions=MESH,
                      frequency_max_hz=FMAX, **SLEEPER)
    misses, hits = TRANSFERS.misses, TRANSFERS.hits
    forces = 1e3 * rng.standard_normal((3, t.size))                   # other forces, the same ground
    reused = propagate(t, forces, sleepers, SOIL, receivers, subdivisions=MESH, frequency_max_hz=FMAX, **SLEEPER)
    assert (TRANSFERS.misses, TRANSFERS.hits) == (misses, hits + 1)
    TRANSFERS.clear()
    fresh = propagate(t, forces, sleepers, SOIL, receivers, subdivisions=MESH, frequency_max_hz=FMAX, **SLEEPER)
    np.testing.assert_array_equal(reused.velocity_m_s, fresh.velocity_m_s)
    assert not np.array_equal(first.velocity_m_s, fresh.velocity_m_s)
    # another soil, or other receivers, are not served the kept transfer
    more_damped = dataclasses.replace(SOIL, loss_factor=0.1)
    for soil, points in ((more_damped, receivers), (SOIL, [[0.3, 2.5], [0.3, 6.0]])):
        misses = TRANSFERS.misses
        other = propagate(t, forces, sleepers, soil, points, subdivisions=MESH, frequency_max_hz=FMAX, **SLEEPER)
        assert TRANSFERS.misses == misses + 1
        assert not np.allclose(other.velocity_m_s, fresh.velocity_m_s, rtol=1e-3, atol=0)


def _moving_load(t, sleeper_x, speed_m_s=6.0):
    """Forces of a wheel load passing the sleepers (a 0.1 s pulse each) plus an impact at 3 m."""
    arrival = 0.1 + sleeper_x[:, None] / speed_m_s
    pulse = 4e4 * np.exp(-((t[None] - arrival) / 0.05) ** 2)
    impact = 3e3 * np.exp(-((t[None] - 0.1 - 3.0 / speed_m_s) / 0.004) ** 2) * np.exp(-(sleeper_x[:, None] - 3.0) ** 2)
    return 1e4 + pulse + impact


def test_transfer_on_the_response_grid_is_the_record_grid_transfer_when_as_long():
    from urva_exudyn.soil.propagate import lowpass_taper, response_transfer
    import scipy.fft
    mesh = RectangleMesh(0.24, 2.6, *MESH)
    points = np.array([[0.0, 3.0], [4.0, 6.0]])
    dt, n = 1e-3, 600
    f = scipy.fft.rfftfreq(n, dt)
    taper = lowpass_taper(f, FMAX)
    kept = np.flatnonzero(taper > 0)
    direct = transfer_to_points(foundation_response(mesh, SOIL, f[kept]), points) * taper[kept, None]
    same = response_transfer(ground_model(SOIL), mesh, points, dt, n, n, kept, FMAX, 0.8)
    np.testing.assert_allclose(same, direct, rtol=0, atol=1e-12 * np.abs(direct).max())


def test_response_grid_reproduces_the_record_grid_on_a_pass_by():
    """The resampled transfer cuts the impulse response to [-PRECURSOR_S, D] (below EXACT_BELOW_HZ it is
    the record grid's): against the record grid, at 2 and 8 m from a 7 m run of sleepers, measured
    0.001 and 0.013 % (RMS) in displacement, 0.04 and 0.54 % in velocity; the bound is 1 %."""
    t = np.arange(3000) * 1e-3
    sleeper_x = np.arange(12) * 0.6
    forces = _moving_load(t, sleeper_x)
    receivers = np.array([[3.0, 2.0], [3.0, 8.0]])
    runs = {grid: propagate(t, forces, sleeper_x, SOIL, receivers, subdivisions=MESH, frequency_max_hz=FMAX,
                            transfer_grid=grid, **SLEEPER) for grid in ("record", "response")}
    assert "resampled" in runs["response"].padding and "resampled" not in runs["record"].padding
    for quantity in ("displacement_m", "velocity_m_s"):
        exact, fast = getattr(runs["record"], quantity), getattr(runs["response"], quantity)
        error = np.sqrt(np.mean((fast - exact) ** 2, axis=1) / np.mean(exact ** 2, axis=1))
        assert np.all(error < 0.01), (quantity, error)


def test_unknown_transfer_grid_is_refused():
    t = np.arange(200) * 1e-3
    with pytest.raises(InputError, match="transfer_grid"):
        propagate(t, np.ones((1, t.size)), [0.0], SOIL, [[0.0, 3.0]], subdivisions=MESH, frequency_max_hz=FMAX,
                  transfer_grid="coarse", **SLEEPER)

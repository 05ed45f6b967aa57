"""Rail-head and wheel geometry (urva_exudyn.irregularity) against analytic and independent references."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.signal import welch

from urva_exudyn.errors import InputError
from urva_exudyn.rail_profile import DippedJoint, ProfileSum, Roughness, SampledProfile, SmoothRail, Step, SteppedJoint, step_profile, read_profile_csv
from urva_exudyn.irregularity import profile_from_table, profiles_from_tables
from urva_exudyn.wheel import CircularWheel, FlattedWheel, centre_path, step_contact_phases, tabulate_centre_path
from urva_exudyn.tomlio import Table

R = 0.34        # wheel radius (not in the paper; typical low-floor tram wheels 0.30-0.34 m)
H = 1e-3        # paper section 4: step height 1 mm
L = 5e-3        # ... and length 5 mm
XS = 2.0        # step position


def pivot_arc(x_corner, x_c, radius=R, h=H):
    """Centre height while pivoting on a corner of height h at x_corner (analytic)."""
    return np.sqrt(radius ** 2 - (x_corner - x_c) ** 2) - (radius - h)


def analytic_step_path(x_c):
    reach = math.sqrt(2 * R * H - H * H)
    z = np.zeros_like(x_c)
    front = (x_c >= XS - reach) & (x_c < XS)
    top = (x_c >= XS) & (x_c <= XS + L)
    rear = (x_c > XS + L) & (x_c <= XS + L + reach)
    z[front] = pivot_arc(XS, x_c[front])
    z[top] = H
    z[rear] = pivot_arc(XS + L, x_c[rear])
    return z


def brute_force_path(height, radius, x_c, depth=0.0, angle=0.0, dtheta=2e-6, theta_max=0.3):
    """Independent reference: the wheel boundary sampled as points, rotated by rolling, lowered onto the rail.

    Boundary points (arc outside the flat, and the flat's chord) in the wheel
    frame at angle theta from the downward vertical; the wheel at x_c has
    turned by -x_c / R.  z_c = max over points of r(x_c + X) - (Y + R).
    """
    theta = np.arange(-theta_max, theta_max, dtheta)
    out = np.empty(x_c.size)
    for i, xc in enumerate(x_c):            # reference implementation: clarity over speed
        psi = angle - xc / radius
        psi = (psi + np.pi) % (2 * np.pi) - np.pi
        if depth > 0:
            alpha = math.acos(1 - depth / radius)
            on_flat = np.abs(((theta - psi + np.pi) % (2 * np.pi)) - np.pi) < alpha
            arc = theta[~on_flat]
            px, py = radius * np.sin(arc), -radius * np.cos(arc)
            a, b = psi - alpha, psi + alpha
            s = np.linspace(0.0, 1.0, int(2 * radius * math.sin(alpha) / (radius * dtheta)) + 2)
            cx = radius * ((1 - s) * math.sin(a) + s * math.sin(b))
            cy = -radius * ((1 - s) * math.cos(a) + s * math.cos(b))
            px, py = np.concatenate([px, cx]), np.concatenate([py, cy])
        else:
            px, py = radius * np.sin(theta), -radius * np.cos(theta)
        out[i] = np.max(height(xc + px) - (py + radius))
    return out


# ---------------------------------------------------------------------------
# Step: four contact phases and the pivot arc (paper section 4, Figure 11)
# ---------------------------------------------------------------------------

def test_step_phases_are_the_circle_geometry():
    phases = step_contact_phases(R, H, L, XS)
    # hand value: sqrt(2 * 0.34 * 0.001 - 0.001^2) = sqrt(6.79e-4) = 0.0260576 m
    assert XS - phases.encounter_m == pytest.approx(0.0260576, abs=1e-7)
    assert phases.running_on_start_m == XS
    assert phases.running_on_end_m == pytest.approx(XS + L)
    assert phases.departure_m - (XS + L) == pytest.approx(0.0260576, abs=1e-7)
    assert np.allclose(phases.times_s(10.0, x_start_m=XS), [-0.00260576, 0, 0.0005, 0.00310576], atol=1e-8)


def test_step_envelope_follows_the_pivot_arcs_and_the_top():
    x = np.linspace(XS - 0.04, XS + L + 0.04, 16001)
    path = centre_path(Step(XS, H, L), CircularWheel(R), x)
    # corners, xi = 0 and the top are exact candidates: agreement to round-off
    assert np.max(np.abs(path.z_m - analytic_step_path(x))) < 1e-12
    assert path.z_m.max() == pytest.approx(H, abs=1e-15)


def test_step_phases_detected_from_the_envelope():
    """The four phases read off the computed path (z and contact point) sit where the geometry says."""
    phases = step_contact_phases(R, H, L, XS)
    dx = 1e-6
    x = np.arange(XS - 0.03, XS + L + 0.03, dx)
    path = centre_path(Step(XS, H, L), CircularWheel(R), x)
    lifted = np.nonzero(path.z_m > 0)[0]
    on_front = np.isclose(path.contact_x_m, XS, rtol=0, atol=1e-12) & (path.z_m > 0)
    on_rear = np.isclose(path.contact_x_m, XS + L, rtol=0, atol=1e-12) & (path.z_m > 0)
    encounter = x[lifted[0]]
    departure = x[lifted[-1]]
    start_running_on = x[np.nonzero(on_front)[0][-1]]
    end_running_on = x[np.nonzero(on_rear)[0][0]]
    assert abs(encounter - phases.encounter_m) <= dx
    assert abs(start_running_on - phases.running_on_start_m) <= dx
    assert abs(end_running_on - phases.running_on_end_m) <= dx
    assert abs(departure - phases.departure_m) <= dx
    # on the top the contact point is under the centre
    top = (x > XS + dx) & (x < XS + L - dx)
    assert np.allclose(path.contact_x_m[top], x[top], atol=1e-12)


def test_sampled_step_uses_the_generic_grid_path():
    """The same step as a sampled CSV-like profile (near-vertical 1 um flanks) through the general code."""
    eps = 1e-6
    xs = np.array([0.0, XS - eps, XS, XS + L, XS + L + eps, 4.0])
    hs = np.array([0.0, 0.0, H, H, 0.0, 0.0])
    x = np.linspace(XS - 0.03, XS + L + 0.03, 4001)
    path = centre_path(SampledProfile(xs, hs), CircularWheel(R), x)
    # the flanks sit eps outside the corners: the envelope differs by at most eps * max slope (< 0.08)
    assert np.max(np.abs(path.z_m - analytic_step_path(x))) < 0.08 * eps + 1e-12


def test_tabulated_path_interpolation_error_bound():
    table = tabulate_centre_path(Step(XS, H, L), CircularWheel(R), XS - 0.1, XS + 0.1, resolution_m=1e-5)
    phases = step_contact_phases(R, H, L, XS).as_array()
    near_kinks = (phases[:, None] + np.linspace(-3e-5, 3e-5, 6001)[None, :]).ravel()
    x = np.concatenate([np.random.default_rng(0).uniform(XS - 0.1, XS + 0.1, 20000), near_kinks])
    error = np.abs(table.z_at(x) - analytic_step_path(x))
    # kink at encounter/departure: slope jumps by reach/(R - h) = 0.0768 -> dx/4 * 0.0768 = 1.9e-7;
    # at the corners (start/end of running-on) the slope jumps by the same; the arcs' curvature ~1/R adds dx^2/8/R
    bound = 1e-5 / 4 * math.sqrt(2 * R * H - H * H) / (R - H) + (1e-5) ** 2 / 8 / (R - 0.03)
    assert error.max() <= bound
    assert error.max() > 0.1 * bound          # the bound is not vacuous: linear interpolation is this coarse
    # the table's own a-posteriori estimate bounds the true error too
    assert error.max() <= table.interpolation_error_estimate_m <= 2 * bound
    # the scalar path (for the contact callback) is the same interpolant
    assert all(abs(table.value(float(v)) - float(table.z_at(v))) < 1e-15 for v in x[:200])
    # derivative of the interpolant: on the front arc it approaches the analytic slope
    xf = XS - 0.01
    analytic_slope = (XS - xf) / math.sqrt(R ** 2 - (XS - xf) ** 2)
    assert table.slope_at(xf) == pytest.approx(analytic_slope, rel=1e-3)
    assert table.z_at(XS - 1.0) == table.z_m[0]
    # contact point: under the centre before encounter, on the front corner while pivoting, on the top, rear corner
    phases = step_contact_phases(R, H, L, XS)
    probe = np.array([phases.encounter_m - 1e-3, XS - 0.01, XS + 0.002, XS + L + 0.01])
    assert np.allclose(table.contact_x_at(probe), [probe[0], XS, probe[2], XS + L], atol=1e-12)


# ---------------------------------------------------------------------------
# Wheel flat
# ---------------------------------------------------------------------------

def test_flat_chord_and_depth():
    d = 1e-3
    wheel = FlattedWheel(R, d)
    assert wheel.chord_m == pytest.approx(2 * math.sqrt(2 * R * d - d * d), rel=1e-14)
    # first-order form sqrt(8 R d): relative difference d / (4 R) to first order
    assert wheel.chord_m / math.sqrt(8 * R * d) - 1 == pytest.approx(-d / (4 * R), rel=0.01)
    assert FlattedWheel.from_length(R, wheel.chord_m).depth_m == pytest.approx(d, rel=1e-10)
    # the flat at the bottom on a smooth rail: the centre drops by d exactly; flat contour height d at xi = 0
    path = centre_path(SmoothRail(), wheel, np.array([0.0]))
    assert path.z_m[0] == pytest.approx(-d, abs=1e-15)
    assert wheel.contour(np.array([0.0]), 0.0)[0] == pytest.approx(d, abs=1e-15)


def test_flat_on_smooth_rail_follows_the_corner_pivot_formula():
    """z_c = R (cos(alpha - |psi|) - 1) while the flat is under the wheel, 0 otherwise."""
    d = 0.8e-3
    wheel = FlattedWheel(R, d, angle_rad=0.3)
    x = np.linspace(0.0, 0.2, 20001)
    path = centre_path(SmoothRail(), wheel, x)
    alpha = math.acos(1 - d / R)
    psi = np.abs(0.3 - x / R)
    expected = np.where(psi < alpha, R * (np.cos(alpha - np.minimum(psi, alpha)) - 1), 0.0)
    assert np.max(np.abs(path.z_m - expected)) < 1e-15
    assert path.z_m.min() == pytest.approx(-d, abs=1e-8)
    # the drop lasts the arc 2 R alpha (about the chord) of travel
    dropped = x[path.z_m < -1e-12]
    assert dropped[-1] - dropped[0] == pytest.approx(2 * R * alpha, abs=2e-5)


def test_flat_recurs_every_revolution():
    d = 0.5e-3
    wheel = FlattedWheel(R, d, angle_rad=0.2)
    table = tabulate_centre_path(SmoothRail(), wheel, 0.0, 8.0, resolution_m=1e-4)
    z = table.z_m
    # local minima of the dips (the bottoms, z ~ -d)
    is_min = (z[1:-1] < z[:-2]) & (z[1:-1] <= z[2:]) & (z[1:-1] < -0.9 * d)
    x_min = table.x_m[1:-1][is_min]
    assert x_min.size == 4                                       # 8 m / (2 pi 0.34 m) = 3.7 -> 4 dips from 0.068 m
    assert np.allclose(np.diff(x_min), 2 * math.pi * R, atol=1e-4)
    assert x_min[0] == pytest.approx(0.2 * R, abs=1e-4)
    assert np.allclose(x_min, wheel.bottom_positions(0.0, 8.0), atol=1e-4)
    # each dip reaches the depth d: exactly at the bottoms, and within the V's slope sin(alpha) * dx / 2 on the table
    assert np.allclose(centre_path(SmoothRail(), wheel, x_min).z_m, -d, atol=1e-4 * math.sin(wheel.half_angle_rad))
    assert np.allclose(centre_path(SmoothRail(), wheel, wheel.bottom_positions(0.0, 8.0)).z_m, -d, atol=1e-15)
    assert np.all(z[is_min.nonzero()[0] + 1] <= -d + 0.5e-4 * math.sin(wheel.half_angle_rad))


def test_flatted_wheel_over_step_and_dip_against_brute_force():
    """Independent reference: wheel boundary as points, rotated by rolling, lowered onto the rail."""
    profile = Step(XS, H, L) + DippedJoint(XS + 0.1, 0.6e-3, 0.08, "cosine") + SteppedJoint(XS + 0.2, -0.4e-3)
    d = 0.7e-3
    wheel = FlattedWheel(R, d, angle_rad=(XS + 0.01) / R)     # flat under the wheel just after the step
    x = np.concatenate([np.linspace(XS - 0.03, XS + 0.04, 60), np.linspace(XS + 0.05, XS + 0.23, 30)])
    path = centre_path(SmoothRail() + profile, wheel, x)
    reference = brute_force_path(profile.height, R, x, depth=d, angle=wheel.angle_rad)
    # brute force misses a rail corner by up to half a boundary spacing (R * 2e-6 rad): error <= slope (0.1) * 6.8e-7
    assert np.max(np.abs(path.z_m - reference)) < 1e-7
    assert np.ptp(path.z_m) > 1e-3                             # the case is not trivial


def test_circular_wheel_over_long_dip_follows_profile_plus_curvature_term():
    """Slowly varying rail: z_c = r + R r'^2 / 2 to leading order (contact at xi = R r')."""
    dip = DippedJoint(5.0, 1e-3, 1.0, "cosine")
    x = np.linspace(4.55, 5.45, 901)
    path = centre_path(dip, CircularWheel(R), x)
    u = np.pi * (x - 5.0) / 0.5
    r = -0.5e-3 * (1 + np.cos(u))
    slope = 0.5e-3 * np.sin(u) * np.pi / 0.5
    correction = R * slope ** 2 / 2                             # up to 1.7e-6 m
    assert np.max(np.abs(path.z_m - (r + correction))) < 1e-7
    assert np.max(correction) > 1e-6                             # the check can tell the correction


def test_wheel_bridges_a_short_deep_v_dip():
    """A 10 mm long, 1 mm deep V dip: the wheel rests on both edges, z = -(R - sqrt(R^2 - b^2))."""
    b = 5e-3
    path = centre_path(DippedJoint(1.0, 1e-3, 2 * b, "v"), CircularWheel(R), np.array([1.0]))
    assert path.z_m[0] == pytest.approx(-(R - math.sqrt(R * R - b * b)), rel=1e-9)


# ---------------------------------------------------------------------------
# Roughness
# ---------------------------------------------------------------------------

def test_roughness_psd_recovered_by_welch():
    """Realised PSD (Welch, Hann, 50 % overlap) against the asked S(n) = S0 (n/n0)^-slope, per octave.

    Tolerance: for a Gaussian process the Welch estimate averaged over m bins of
    K segments has a relative standard error of about 1.43 / sqrt(K m) (Hann
    50 % overlap: 1.06 / K per bin; adjacent-bin correlation 4/9 gives 1.94 / m).
    Random phases with deterministic amplitudes scatter less (measured over
    40 seeds: 0.6-2.1 %), so 3 of those sigmas is a safe and still sharp bound
    (a factor 2 in the one-sided PSD, or a slope off by 0.1 over a decade, fails it).
    """
    rough = Roughness(1e-10, 2.5, 11, 0.02, 2.0, 0.0, 200.0)
    spacing = 0.02 / 20
    x = np.arange(0.0, 200.0, spacing)
    r = rough.height(x)
    nperseg = 8192
    n, s = welch(r, fs=1 / spacing, window="hann", nperseg=nperseg, noverlap=nperseg // 2)
    segments = (x.size - nperseg // 2) // (nperseg // 2)
    for lo, hi in [(1, 2), (2, 4), (4, 8), (8, 16), (16, 25)]:
        band = (n >= lo) & (n < hi)
        ratio = np.mean(s[band] / rough.psd(n[band]))
        sigma = 1.43 / math.sqrt(segments * band.sum())
        assert abs(ratio - 1) < 3 * sigma, (lo, hi, ratio, sigma)
    # outside the band there is (almost) nothing: leakage only
    assert np.mean(s[(n > 80) & (n < 200)]) < 1e-4 * rough.psd(50.0)


def test_roughness_variance_is_the_psd_integral():
    s0, slope, n_lo, n_hi, length = 2e-10, 2.0, 0.5, 50.0, 100.0
    rough = Roughness(s0, slope, 3, 1 / n_hi, 1 / n_lo, 0.0, length)
    integral = s0 / (slope - 1) * (n_lo ** (1 - slope) - n_hi ** (1 - slope))
    # realisation variance = sum S(k/L) / L; a monotone S differs from its integral by at most S(n_lo) / L
    assert abs(rough.rms_m ** 2 - integral) <= s0 * n_lo ** -slope / length
    x = np.linspace(0.0, length, 100001)[:-1]
    assert np.mean(rough.height(x) ** 2) == pytest.approx(rough.rms_m ** 2, rel=0.02)


def test_roughness_is_reproducible_and_periodic():
    a = Roughness(1e-9, 2.0, 5, 0.05, 1.0, 10.0, 30.0)
    b = Roughness(1e-9, 2.0, 5, 0.05, 1.0, 10.0, 30.0)
    c = Roughness(1e-9, 2.0, 6, 0.05, 1.0, 10.0, 30.0)
    x = np.linspace(10.0, 30.0, 3001)
    assert np.array_equal(a.height(x), b.height(x))
    assert not np.allclose(a.height(x), c.height(x))
    assert np.allclose(a.height(x + 20.0), a.height(x), atol=1e-15)
    assert abs(np.mean(a.height(x))) < 0.05 * a.rms_m          # no zero-wavenumber part
    with pytest.raises(InputError, match="sample_spacing_m"):
        Roughness(1e-9, 2.0, 5, 0.05, 1.0, 0.0, 30.0, sample_spacing_m=0.02)


def test_circular_wheel_filters_short_roughness():
    """The envelope never lies below the rail under the centre and smooths wavelengths below the contact reach."""
    rough = Roughness(1e-11, 0.0, 1, 0.004, 0.05, 0.0, 2.0)    # white, 4-50 mm
    x = np.linspace(0.5, 1.5, 20001)
    path = centre_path(rough, CircularWheel(R), x)
    assert np.all(path.z_m >= rough.height(x) - 1e-15)
    assert np.std(np.diff(path.z_m)) < 0.5 * np.std(np.diff(rough.height(x)))


# ---------------------------------------------------------------------------
# Profiles: sums, joints, CSV, TOML
# ---------------------------------------------------------------------------

def test_sum_of_profiles():
    step = Step(1.0, 1e-3, 5e-3)
    joint = SteppedJoint(3.0, 0.5e-3, ramp_length_m=0.1)
    dip = DippedJoint(5.0, 1e-3, 0.2, "v")
    total = step + joint + dip
    assert isinstance(total, ProfileSum) and len(total.parts) == 3
    x = np.linspace(0.0, 6.0, 6001)
    assert np.array_equal(total.height(x), step.height(x) + joint.height(x) + dip.height(x))
    assert np.allclose(total.breakpoints(0, 6), [1.0, 1.005, 3.0, 3.1, 4.9, 5.0, 5.1])
    assert sum([step, joint]).height(np.array([3.2]))[0] == pytest.approx(0.5e-3)
    # features far apart: the envelope of the sum is the sum of the envelopes
    xc = np.linspace(0.9, 5.2, 3001)
    wheel = CircularWheel(R)
    parts = sum(centre_path(p, wheel, xc).z_m for p in (step, joint, dip))
    assert np.max(np.abs(centre_path(total, wheel, xc).z_m - parts)) < 1e-12


def test_step_profile_from_conditions():
    assert isinstance(step_profile(7.2, 0.0, 5e-3), SmoothRail)
    assert isinstance(step_profile(7.2, 1e-3, 0.0), SmoothRail)
    assert step_profile(7.2, 1e-3, 5e-3) == Step(7.2, 1e-3, 5e-3)


def test_joint_shapes():
    assert np.allclose(SteppedJoint(1.0, 2e-3).height(np.array([0.99, 1.0, 1.5])), [0, 2e-3, 2e-3])
    assert np.allclose(SteppedJoint(1.0, -2e-3).height(np.array([1.0, 1.01])), [0, -2e-3])
    assert np.allclose(SteppedJoint(1.0, 2e-3, 0.2).height(np.array([1.0, 1.1, 1.2, 2.0])), [0, 1e-3, 2e-3, 2e-3])
    assert np.allclose(DippedJoint(1.0, 1e-3, 0.4, "v").height(np.array([0.8, 0.9, 1.0, 1.3])),
                       [0, -0.5e-3, -1e-3, 0])
    assert np.allclose(DippedJoint(1.0, 1e-3, 0.4).height(np.array([0.8, 0.9, 1.0])), [0, -0.5e-3, -1e-3])


def test_stepped_joint_down_wheel_leaves_the_corner():
    """A step down of h: the wheel pivots on the upper corner and lands sqrt(2 R h - h^2) later."""
    h = 1e-3
    x = np.linspace(0.95, 1.05, 2001)
    path = centre_path(SteppedJoint(1.0, -h), CircularWheel(R), x)
    reach = math.sqrt(2 * R * h - h * h)
    expected = np.where(x <= 1.0, 0.0, np.where(x < 1.0 + reach, np.sqrt(np.maximum(R * R - (x - 1.0) ** 2, 0)) - R, -h))
    assert np.max(np.abs(path.z_m - expected)) < 1e-12


def test_csv_round_trip_and_errors(tmp_path):
    good = tmp_path / "irregularity_joint.csv"
    good.write_text("x_m,height_m\n0.0,0.0\n0.1,0.001\n0.2,0.0\n")
    profile = read_profile_csv(good, position_m=1.0)
    assert np.allclose(profile.height(np.array([1.05, 1.1, 0.5, 3.0])), [0.5e-3, 1e-3, 0.0, 0.0])
    assert np.allclose(profile.breakpoints(0, 5), [1.0, 1.1, 1.2])

    cases = {
        "x_m,height_mm\n0,0\n1,0\n": ("missing column 'height_m'", 1),
        "x_m,height_m\n0,0\n0.1,nan\n0.2,0\n": ("NaN", 3),
        "x_m,height_m\n0,0\n0.2,0\n0.1,0\n": ("strictly increasing", 4),
        "x_m,height_m\n0,0\n0.1,abc\n": ("not a number", 3),
        "x_m,height_m\n0,0\n": ("at least two", 1),
        "x_m,height_m\n0,0\n1\n": ("truncated last line.*fields", 3),
        "x_m,height_m\n0,0\n1\n2,0\n": ("has 1 fields, the header has 2", 3),
        "": ("empty", None),
    }
    for i, (text, (message, line)) in enumerate(cases.items()):
        bad = tmp_path / f"bad{i}.csv"
        bad.write_text(text)
        with pytest.raises(InputError, match=message) as info:
            read_profile_csv(bad)
        assert str(bad) in str(info.value)
        assert info.value.line == line
    with pytest.raises(InputError, match="file not found"):
        read_profile_csv(tmp_path / "none.csv")


def _table(data, tmp_path):
    return Table(data, str(tmp_path / "scenario.toml"), "irregularity[0]")


def test_profile_from_table_all_kinds(tmp_path):
    (tmp_path / "irregularity_profile.csv").write_text("x_m,height_m\n0,0\n0.01,0.0002\n0.02,0\n")
    step = profile_from_table(_table({"kind": "step", "position_m": 7.2, "height_m": 1e-3, "length_m": 5e-3},
                                     tmp_path))
    assert step == Step(7.2, 1e-3, 5e-3)
    joint = profile_from_table(_table({"kind": "stepped_joint", "position_m": 1.0, "height_m": -2e-4}, tmp_path))
    assert joint == SteppedJoint(1.0, -2e-4, 0.0)
    dip = profile_from_table(_table({"kind": "dipped_joint", "position_m": 1.0, "depth_m": 1e-3,
                                     "length_m": 0.3, "shape": "v"}, tmp_path))
    assert dip == DippedJoint(1.0, 1e-3, 0.3, "v")
    rough = profile_from_table(_table({"kind": "roughness", "psd_level_m3": 1e-10, "slope": 2.0, "seed": 4,
                                       "wavelength_min_m": 0.02, "wavelength_max_m": 1.0,
                                       "x_start_m": 0.0, "x_end_m": 20.0}, tmp_path))
    assert rough == Roughness(1e-10, 2.0, 4, 0.02, 1.0, 0.0, 20.0)
    sampled = profile_from_table(_table({"kind": "csv", "path": "irregularity_profile.csv", "position_m": 2.0,
                                         "scale": 2.0}, tmp_path))
    assert sampled.height(np.array([2.01]))[0] == pytest.approx(4e-4)
    total = profiles_from_tables([_table({"kind": "step", "position_m": 1.0, "height_m": 1e-3,
                                          "length_m": 5e-3}, tmp_path),
                                  _table({"kind": "dipped_joint", "position_m": 3.0, "depth_m": 1e-3,
                                          "length_m": 0.3}, tmp_path)])
    assert total.height(np.array([1.0, 3.0])) == pytest.approx([1e-3, -1e-3])
    assert isinstance(profiles_from_tables([]), SmoothRail)


def test_profile_from_table_errors(tmp_path):
    bad = [
        ({"kind": "bump"}, "kind"),
        ({"kind": "step", "position_m": 1.0, "height_m": 1e-3}, "length_m.*required"),
        ({"kind": "step", "position_m": 1.0, "height_m": 0.0, "length_m": 5e-3}, "height_m.*nonzero"),
        ({"kind": "step", "position_m": 1.0, "height_m": 1e-3, "length_m": 5e-3, "lenght_m": 1}, "unknown key"),
        ({"kind": "dipped_joint", "position_m": 1.0, "depth_m": -1e-3, "length_m": 0.3}, "depth_m"),
        ({"kind": "roughness", "psd_level_m3": 1e-10, "slope": 2.0, "seed": 4, "wavelength_min_m": 0.5,
          "wavelength_max_m": 0.1, "x_start_m": 0.0, "x_end_m": 20.0}, "wavelength_max_m"),
        ({"kind": "roughness", "psd_level_m3": 1e-10, "slope": 2.0, "seed": 1.5, "wavelength_min_m": 0.05,
          "wavelength_max_m": 0.1, "x_start_m": 0.0, "x_end_m": 20.0}, "seed"),
        ({"kind": "csv", "path": "missing.csv"}, "file not found"),
    ]
    for data, message in bad:
        with pytest.raises(InputError, match=message) as info:
            profile_from_table(_table(data, tmp_path))
        assert "scenario.toml" in str(info.value) or "missing.csv" in str(info.value)


def test_parameter_checks():
    with pytest.raises(InputError, match="length_m"):
        Step(1.0, 1e-3, 0.0)
    with pytest.raises(InputError, match="depth_m"):
        FlattedWheel(R, 0.2)
    with pytest.raises(InputError, match="radius_m"):
        CircularWheel(-1.0)
    with pytest.raises(InputError, match="height_m"):
        step_contact_phases(R, -1e-3, L)
    with pytest.raises(InputError, match="strictly increasing"):
        SampledProfile(np.array([0.0, 0.0]), np.array([0.0, 1.0]))
    with pytest.raises(InputError, match="x_end_m"):
        tabulate_centre_path(SmoothRail(), CircularWheel(R), 1.0, 0.5)


def test_centre_path_independent_of_blocking_and_order():
    profile = Step(1.0, 1e-3, 5e-3) + Roughness(1e-11, 1.0, 2, 0.005, 0.5, 0.0, 3.0)
    wheel = FlattedWheel(R, 0.4e-3, angle_rad=1.0 / R)
    x = np.random.default_rng(1).uniform(0.9, 1.1, 3000)
    one = centre_path(profile, wheel, x)
    small_blocks = centre_path(profile, wheel, x, block=7)
    assert np.array_equal(one.z_m, small_blocks.z_m)
    assert np.array_equal(one.contact_x_m, small_blocks.contact_x_m)
    grid = centre_path(profile, wheel, x.reshape(60, 50))
    assert grid.z_m.shape == (60, 50) and np.array_equal(grid.z_m.ravel(), one.z_m)
    # a finer envelope grid changes the result by less than the stated bound spacing^2/8 (|r''| + 1/R)
    fine = centre_path(profile, wheel, x, candidate_spacing_m=1e-5)
    assert np.all(fine.z_m >= one.z_m - 1e-15)
    assert np.max(fine.z_m - one.z_m) < 1e-8


def test_a_wheel_path_table_is_kept_for_the_same_wheel_on_the_same_rail_only():
    from urva_exudyn.passby_plan import centre_path_table

    def table(profile, wheel, x_end=2.3):
        return centre_path_table(profile, wheel, 1.7, x_end, (1.7, x_end), 1e-4)

    step = Step(XS, H, L)
    first = table(step, CircularWheel(R))
    assert table(Step(XS, H, L), CircularWheel(R)) is first          # equal by value: the kept table
    flat = table(step, FlattedWheel(R, 3e-4))
    higher = table(Step(XS, 2 * H, L), CircularWheel(R))
    longer = table(step, CircularWheel(R), x_end=2.4)
    for other in (flat, higher, longer):
        assert other is not first
    x = np.linspace(1.75, 2.25, 501)
    fresh = tabulate_centre_path(step, CircularWheel(R), 1.7 - 0.01, 2.3 + 0.01, 1e-4)   # the same margins
    np.testing.assert_array_equal(np.array([first.value(v) for v in x]), np.array([fresh.value(v) for v in x]))
    assert max(abs(higher.value(v) - first.value(v)) for v in x) > 0.5 * H

"""Issue 22: friction dampers with a free stroke (``suspension.damper_free_stroke``): the
lost motion in the model, the rig's loop, the SDOF twin's describing function and the
modal states."""

from __future__ import annotations

import dataclasses
import math

import numba
import numpy as np
import pytest

from washsim3d import sdof
from washsim3d.machine import names
from washsim3d.machine.model import build_model
from washsim3d.machine.parameter_sets import parameter_set, resonance_friction
from washsim3d.machine.params import SdofParams
from washsim3d.quantities import override
from washsim3d.studies.modes import modes
from washsim3d.studies.rigs import damper_loop, free_stroke_loop_energy

FREE = 0.004  # m: the free stroke the tests use (the designed machine's order)


def _with_free_stroke(free: float = FREE, **more: float) -> object:
    return override(parameter_set("thesis_2002_designed"), {"suspension.damper_free_stroke": free, **more})


def test_each_friction_damper_gets_a_limited_joint_of_its_free_stroke():
    model = build_model(_with_free_stroke())
    for damper in names.DAMPERS:
        joint = model.joint(names.damper_free_stroke_joint(damper))
        assert joint.limited[0] == 1
        assert tuple(joint.range) == pytest.approx((-FREE, FREE))
        assert joint.stiffness[0] == 0.0
    # the machine's mass is unchanged: the sleeve and the bush share the damper's mass
    base = build_model(parameter_set("thesis_2002_designed"))
    assert sum(model.body_mass) == pytest.approx(sum(base.body_mass), rel=1e-12)


def test_a_damper_kind_other_than_friction_has_no_free_stroke():
    # A design that switches the designed machine's dampers to an MR law keeps the machine
    # otherwise: the free stroke is the friction dampers' own, so none is built, and the
    # SDOF reduction has none either.
    params = _with_free_stroke(**{"suspension.damper_kind": "mr"})
    model = build_model(params)
    for damper in names.DAMPERS:
        assert model.joint(names.damper_bush_joint(damper)) is not None
        with pytest.raises(KeyError):
            model.joint(names.damper_free_stroke_joint(damper))
    assert params.to_sdof().damper_free_stroke == 0.0


@pytest.mark.parametrize("amplitude", [0.003, 0.006, 0.012])
def test_rig_loop_matches_the_lost_motion_law(amplitude):
    # Reference: a Coulomb level F_c with viscous part c behind a lost motion of +/-s under
    # x = X sin(omega t) slides from sin(theta_1) = -1 + 2 s / X to each reversal:
    # 4 F_c (X - s) + c omega X^2 (pi/2 - theta_1 - sin(2 theta_1)/2), nothing for X <= s.
    # Tolerance 4 F_c x 100 um: the stops are MuJoCo limits of a 2-step time constant, as
    # stiff as m_eff / tc^2 = 0.3 kg / (0.5 ms)^2 = 1.2e6 N/m, so the sleeve sinks about
    # F_c / 1.2e6 = 80 um (99 N) into each, which the lost motion loses (measured: 52 um at
    # X = 6 mm); its 0.5 N s/m keeps a little more.
    params = _with_free_stroke(**{"suspension.damper_bush_stiffness": 0.0})
    loop = damper_loop(params, kind="friction", amplitude_m=amplitude, freq_hz=2.5)
    expected = free_stroke_loop_energy(
        amplitude_m=amplitude,
        omega=2 * math.pi * 2.5,
        friction=loop["friction_n"],
        damping=loop["damping_ns_per_m"],
        free_stroke=FREE,
    )
    assert loop["energy_expected_j"] == pytest.approx(expected)
    if amplitude <= FREE:
        assert abs(loop["energy_j"]) < 0.01 * 4 * loop["friction_n"] * amplitude
    else:
        assert loop["energy_j"] == pytest.approx(expected, abs=4 * loop["friction_n"] * 100e-6)


def test_lost_motion_law_reduces_to_eq_2_1_without_a_free_stroke():
    # s = 0: the describing function's 4 F_c X + pi c omega X^2 (thesis eq. 2.1 + viscous)
    e = free_stroke_loop_energy(amplitude_m=0.01, omega=15.0, friction=66.0, damping=20.0, free_stroke=0.0)
    assert e == pytest.approx(4 * 66.0 * 0.01 + math.pi * 20.0 * 15.0 * 0.01**2, rel=1e-12)


def test_first_harmonic_of_the_lost_motion():
    # Energy per cycle pi b X must be 4 F (X - s) (the loop above); a = 0 at s = 0 and at
    # X = s; nothing below s. Exact identities, so 1e-12.
    f, s = 100.0, 0.004
    for x in (0.005, 0.01, 0.05):
        a, b = sdof.free_stroke_harmonics(x, f, s)
        assert math.pi * b * x == pytest.approx(4 * f * (x - s), rel=1e-12)
        assert a > 0
    assert sdof.free_stroke_harmonics(0.003, f, s) == (0.0, 0.0)
    assert sdof.free_stroke_harmonics(0.01, f, 0.0) == pytest.approx((0.0, 4 * f / math.pi))


def test_sdof_twin_without_free_stroke_is_unchanged():
    # A free stroke of 1 pm is the closed-form describing function (friction_steady's
    # quadratic), at speeds where the friction slides, to within its in-phase part, which
    # goes as sqrt(s / X) = 5e-6 here: tolerance 1e-4.
    p = SdofParams(damper_friction=120.0, damping=60.0)
    for rpm in (160.0, 250.0, 400.0):
        w = rpm * sdof.RPM
        closed = sdof.friction_steady(w, p)
        tiny = sdof.friction_steady(w, dataclasses.replace(p, damper_free_stroke=1e-12))
        assert tiny.amplitude_m == pytest.approx(closed.amplitude_m, rel=1e-4)
        assert tiny.vertical_force_n == pytest.approx(closed.vertical_force_n, rel=1e-4)


def test_sdof_free_stroke_solved_at_every_speed_of_an_array():
    # The run summary evaluates the twin at every sample's speed in one call (a vectorised
    # bisection). Reference: its own defining equation, |(D X + a(X)) + i (omega c X + b(X))|
    # = m_u omega^2 with a, b from free_stroke_harmonics (X > s), or the free eq. 2.5 with
    # X <= s; tolerance 1e-9 of F_0: X is bracketed to 1e-12 s, and d(a)/dX is unbounded only
    # as X -> s (measured worst 3e-10). The scalar call gives the same X at each speed.
    p = SdofParams(damping=60.0, unbalance=0.2, damper_friction=120.0, damper_free_stroke=FREE)
    w = np.linspace(20.0, 1000.0, 400) * sdof.RPM
    steady = sdof.steady_state(w, p)
    x = steady.amplitude_m
    assert not steady.stuck.any()
    for wi, xi in zip(w, x, strict=True):
        f0 = p.unbalance * wi**2
        d, wc = p.stiffness - p.mass * wi**2, wi * p.damping
        a, b = sdof.free_stroke_harmonics(xi, p.damper_friction, FREE)
        assert math.hypot(d * xi + a, wc * xi + b) == pytest.approx(f0, rel=1e-9)
    both = (x > FREE).sum(), (x <= FREE).sum()
    assert min(both) > 10  # both branches taken along the ramp
    picks = [0, 57, 123, 399]
    scalar = [sdof.friction_steady(float(w[i]), p).amplitude_m for i in picks]
    assert scalar == pytest.approx(x[picks], rel=1e-12)


@numba.njit(cache=True)
def _time_domain_amplitude(m, k, c, f0, w, fc, s, dt, n, last):  # noqa: ANN001, ANN202
    # M x'' + c x' + k x + F_fr = f0 sin(w t); a massless sleeve in a slot of +/-s: it follows
    # the rod inside the slot and the friction pushes only while the rod drives it into a stop
    x = v = q = 0.0
    high, low = -1e9, 1e9
    for i in range(n):
        pushing = (q >= s and v > 0.0) or (q <= -s and v < 0.0)
        friction = (fc if v > 0.0 else -fc) if pushing else 0.0
        v += (f0 * math.sin(w * i * dt) - k * x - c * v - friction) / m * dt
        x += v * dt
        q = min(s, max(-s, q + v * dt))
        if i >= n - last:
            high, low = max(high, x), min(low, x)
    return 0.5 * (high - low)


@pytest.mark.parametrize(("rpm", "measured_error"), [(130.0, 0.031), (160.0, 0.105), (250.0, 0.029)])
def test_sdof_free_stroke_describing_function_against_time_domain(rpm, measured_error):
    # Reference: the same SDOF (thesis eq. 2.2 with the free-stroke friction) integrated in
    # time, 40 s (20 decay times of the free bounce) at 4000 steps per forcing period, the
    # amplitude over the last 5 periods. The describing function keeps the first harmonic
    # only; the free stroke's force is a pulse rich in harmonics, so its error is a few % off
    # resonance and about 10 % at it (measured below). Tolerance: the measured error + 2 %.
    p = SdofParams(damping=60.0, unbalance=0.2, damper_friction=120.0, damper_free_stroke=FREE)
    w = rpm * sdof.RPM
    dt = 2 * math.pi / w / 4000
    n = int(40.0 / dt)
    reference = _time_domain_amplitude(
        p.mass, p.stiffness, p.damping, p.unbalance * w * w, w, p.damper_friction, FREE, dt, n, 5 * 4000
    )
    twin = sdof.friction_steady(w, p).amplitude_m
    assert twin == pytest.approx(reference, rel=measured_error + 0.02)


def test_resonance_friction_keeps_c_eq_with_a_free_stroke():
    # The friction sized for the SDOF's c_eq = 515 N s/m at its resonance: with the free
    # stroke, 4 F (1 - s/X) / (pi omega X) + the viscous parts = 515 exactly (identity).
    params = _with_free_stroke()
    s = dataclasses.replace(
        params.suspension, damper_friction=resonance_friction(params.suspension, SdofParams())
    )
    target = SdofParams()
    x, w = target.peak_amplitude, target.natural_frequency
    total = s.vertical_friction * (1 - s.vertical_free_stroke / x)
    assert 4 * total / (math.pi * w * x) + s.vertical_damping == pytest.approx(target.damping, rel=1e-9)


def test_stuck_state_frees_free_stroke_dampers():
    # While the dampers stick within their free stroke, they carry no force: the stuck
    # state's modes are those of the machine without dampers (friction and viscous part 0)
    # in the describing state. Tolerance 0.5 %: held, the two 0.15 kg sleeves ride on the
    # tub (0.3 kg of 61 kg: 0.25 % in frequency, measured 0.28 %); ratios within 0.01.
    params = _with_free_stroke(**{"suspension.side_damper_friction": 0.0})
    stroke = 0.02  # the gasket linearised at one stroke in both
    stuck = [
        m for m in modes(params, state="stuck", stroke_m=stroke, max_freq_hz=5.0) if m.damping_ratio < 0.999
    ]
    bare = override(params, {"suspension.damper_friction": 0.0, "suspension.damper_damping": 0.0})
    free = [m for m in modes(bare, stroke_m=stroke, max_freq_hz=5.0) if m.damping_ratio < 0.999]
    assert len(stuck) == len(free) > 3
    for a, b in zip(stuck, free, strict=True):
        assert a.freq_hz == pytest.approx(b.freq_hz, rel=5e-3)
        assert a.damping_ratio == pytest.approx(b.damping_ratio, abs=0.01)


def test_describing_state_scales_the_dampers_by_the_engaged_share():
    # At a stroke of 2 s, half of each damper's describing-function damping acts: its
    # modes equal those of the same machine without a free stroke and half the friction.
    params = _with_free_stroke()
    half = override(
        params,
        {
            "suspension.damper_free_stroke": 0.0,
            "suspension.damper_friction": params.suspension.damper_friction / 2,
        },
    )
    stroke = 2 * FREE
    a = [m for m in modes(params, stroke_m=stroke, max_freq_hz=5.0) if m.damping_ratio < 0.999]
    b = [m for m in modes(half, stroke_m=stroke, max_freq_hz=5.0) if m.damping_ratio < 0.999]
    assert [round(m.freq_hz, 6) for m in a] == [round(m.freq_hz, 6) for m in b]
    assert np.allclose([m.damping_ratio for m in a], [m.damping_ratio for m in b], rtol=1e-6)

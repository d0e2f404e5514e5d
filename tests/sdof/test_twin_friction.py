"""The thesis's dry-friction damper (eq. 2.1) in the SDOF: the describing function, Den
Hartog's exact steady solution, the event-based twin, and the 3D friction machine against it."""

from __future__ import annotations

import math

import numpy as np
import pytest

from washsim3d import sdof
from washsim3d.control.controllers import Passive
from washsim3d.machine.parameter_sets import thesis_2002
from washsim3d.machine.params import SdofParams
from washsim3d.quantities import override
from washsim3d.sim.twin import TwinDamper, _friction_step, simulate_twin

FRICTION = {"suspension.damper_kind": "friction", "suspension.damper_friction": 80.0,
            "suspension.damper_damping": 30.0}  # fmt: skip
"""The friction machine until the ``thesis_2002_friction`` preset exists: 80 N per damper
(its vertical c_eq = 8 F_c cos(theta) / (pi omega_n X_peak) plus the viscous parts is about
the thesis's 515 N s/m at the SDOF resonance peak) and a 30 N s/m viscous part."""


def friction_machine():
    return override(thesis_2002(), FRICTION)


def test_friction_reduction_is_2_fc_cos_theta_and_thesis_2002_has_none():
    # Each damper leaning theta strokes x cos(theta) and pushes F_c cos(theta) vertically.
    params = friction_machine()
    theta = params.suspension.damper_angle
    assert params.to_sdof().damper_friction == pytest.approx(2 * 80.0 * math.cos(theta), rel=1e-12)
    assert thesis_2002().to_sdof().damper_friction == 0.0
    damper = TwinDamper.of_machine(params)
    assert damper.kind == "friction"
    assert damper.friction == params.suspension.vertical_friction
    assert damper.damping == params.suspension.vertical_damping


def test_describing_function_reduces_to_eq_2_5_and_sticks_below_4fc_over_pi():
    # F_C = 0: the describing function is eq. 2.5 and eq. 2.9 exactly (same algebra).
    p = SdofParams()
    for rpm in (60.0, 155.0, 600.0):
        w = rpm * sdof.RPM
        steady = sdof.friction_steady(w, p)
        assert steady.amplitude_m == pytest.approx(float(sdof.amplitude(w, p)), rel=1e-12)
        assert steady.vertical_force_n == pytest.approx(float(sdof.vertical_force(w, p)), rel=1e-12)
    # c_eq = 4 F_C / (pi omega X): a 145 N level at 16.2 rad/s and 22 mm is 518 N s/m.
    c_eq = float(sdof.equivalent_damping(16.2, 0.022, 145.0))
    assert c_eq == pytest.approx(4 * 145 / (math.pi * 16.2 * 0.022)) and 515 < c_eq < 520
    # No continuous motion where m_u omega^2 <= 4 F_C / pi (Den Hartog's stop region).
    q = SdofParams(damping=79.3, damper_friction=145.0)
    w_stop = math.sqrt(4 * 145.0 / math.pi / q.unbalance)
    assert sdof.friction_steady(0.999 * w_stop, q).stuck
    assert not sdof.friction_steady(1.001 * w_stop, q).stuck


def test_den_hartog_exact_solution_is_eq_2_5_without_friction_and_near_the_describing_function():
    # Reference: Den Hartog 1931 (exact non-stop solution); F_C = 0 must give eq. 2.5 to
    # rounding. With friction, the describing function is exact for the first harmonic only:
    # at 1000 rpm (F_C / F_0 = 0.02) the two agree to 1e-3, at 250 rpm they differ by a few %.
    for rpm in (100.0, 180.0, 1000.0):
        w = rpm * sdof.RPM
        x, nonstop = sdof.den_hartog_amplitude(w, SdofParams())
        assert nonstop and x == pytest.approx(float(sdof.amplitude(w, SdofParams())), rel=1e-9)
    q = SdofParams(damping=79.3, damper_friction=145.0)
    x, nonstop = sdof.den_hartog_amplitude(1000 * sdof.RPM, q)
    assert nonstop and x == pytest.approx(sdof.friction_steady(1000 * sdof.RPM, q).amplitude_m, rel=1e-3)
    x, nonstop = sdof.den_hartog_amplitude(250 * sdof.RPM, q)
    assert nonstop and 0.0 < sdof.friction_steady(250 * sdof.RPM, q).amplitude_m / x - 1.0 < 0.05
    assert not sdof.den_hartog_amplitude(160 * sdof.RPM, q)[1]  # stick-slip there: no non-stop motion


@pytest.mark.parametrize("rpm", [180.0, 250.0, 1000.0])
def test_twin_peak_amplitude_is_den_hartogs_exact_steady_solution(rpm):
    # The event-based twin from rest, 14 s: its peak amplitude over the last 5 revolutions
    # against the exact steady solution. Measured 1e-5 or better at 20 s; 2e-4 bounds what is
    # left of the start transient at 14 s (zeta = 0.04 and friction, slowest at high speed)
    # together with RK4 at 0.2 ms; a regularised sign(v) or a missed stick would be off by %.
    q = SdofParams(damping=79.3, damper_friction=145.0)
    w = rpm * sdof.RPM
    damper = TwinDamper(kind="friction", damping=q.damping, friction=q.damper_friction)
    tr = simulate_twin(q, Passive(), speed_rpm=lambda t: rpm, duration=14.0, damper=damper, sample_every=1)
    last = tr.time >= tr.time[-1] - 5 * 2 * math.pi / w
    peak = 0.5 * np.ptp(tr.displacement[last])
    exact, nonstop = sdof.den_hartog_amplitude(w, q)
    assert nonstop
    assert peak == pytest.approx(exact, rel=2e-4)


def test_friction_step_free_decay_is_exact_and_sticks():
    # Exact solution of M x'' + k x + F_C sign x' = 0 from x0 at rest: on half-cycle j (from
    # t_j = j pi / omega_n, slip s_j = -1, +1, ...) x = -s_j F_C / k + (x_j + s_j F_C / k)
    # cos(omega_n (t - t_j)); the amplitude falls by 2 F_C / k each half-cycle and the motion
    # stops at the first turning point with k |x| <= F_C. 11 mm, 20 N, 16000 N/m: turning
    # points -8.5, +6.0, -3.5, +1.0 mm, then stuck at +1.0 mm from t = 4 pi / omega_n on.
    # Tolerance 1e-8 m at every step: RK4 at 0.2 ms (omega dt = 3e-3) with the events located
    # to 1e-13 of a step (a step switching the sign only at its end would leave a velocity
    # error of up to 2 F_C dt / M = 1.3e-4 m/s at each reversal, micrometres in x).
    m, k, fc, x0 = 61.0, 16000.0, 20.0, 0.011
    wn = math.sqrt(k / m)
    half = math.pi / wn

    def other(x, v, th, w, alpha, active):
        return -k * x

    def exact(t):
        xj = x0
        for j in range(4):
            s = -1.0 if j % 2 == 0 else 1.0
            if t <= (j + 1) * half:
                return -s * fc / k + (xj + s * fc / k) * math.cos(wn * (t - j * half))
            xj = -s * fc / k - (xj + s * fc / k)
        return xj

    dt, x, v, slip = 2e-4, x0, 0.0, -1.0
    worst = 0.0
    for step in range(int(1.5 / dt)):
        x, v, slip, held = _friction_step(other, fc, m, x, v, slip, 0.0, 0.0, 0.0, 0.0, dt)
        worst = max(worst, abs(x - exact((step + 1) * dt)))
    assert worst < 1e-8
    assert slip == 0.0 and v == 0.0 and x == pytest.approx(0.001, abs=1e-9)
    assert held == pytest.approx(-k * x)  # the static friction holds the spring


def test_vertical_friction_machine_matches_its_twin_within_2_percent():
    # Cabinet fixed, tub on its vertical slide: eq. 2.2 with the eq. 2.1 damper; the 3D
    # machine's tendon frictionloss (soft stiction, 2 ms) against the event-based twin over
    # the same window from rest. 2 %: the bound; measured 0.85 % at most on the full
    # ladder (the V dampers' geometry over +-20 mm of stroke). 100 rpm: both stuck (the
    # unbalance's 77 N is below the 145 N vertical friction): the 3D tub creeps < 1 um.
    from washsim3d.studies.validate_sdof import run_ladder

    speeds = (100.0, 180.0, 400.0, 1000.0)
    rows = run_ladder(friction_machine(), speeds_rpm=speeds, configurations=("vertical",), settle_s=2.0)
    stuck = [r for r in rows if r.stuck]
    assert [r.speed_rpm for r in stuck] == [100.0]
    assert stuck[0].mjcf_amplitude_m < 1e-6 and stuck[0].rel_error is None
    for r in rows:
        if not r.stuck:
            assert abs(r.rel_error) < 0.02, r
            assert r.reference.startswith("friction twin") and r.describing_function_m > 0


@pytest.mark.slow
def test_vertical_friction_machine_full_ladder():
    # The criterion: <= 2 % at >= 8 speeds from 60 to 1400 rpm (moving speeds; 60 and
    # 100 rpm stick in both models). Measured: 0.85 % worst (180 rpm).
    from washsim3d.studies.validate_sdof import DEFAULT_SPEEDS_RPM, run_ladder

    rows = run_ladder(friction_machine(), speeds_rpm=DEFAULT_SPEEDS_RPM, configurations=("vertical",))
    moving = [r for r in rows if not r.stuck]
    assert len(moving) >= 8
    assert min(r.speed_rpm for r in rows) <= 60 and max(r.speed_rpm for r in rows) >= 1400
    assert all(abs(r.rel_error) < 0.02 for r in moving), moving
    assert all(r.mjcf_amplitude_m < 1e-6 for r in rows if r.stuck)


def test_sdof_cli_reduces_a_friction_machine_with_the_describing_function():
    # `washsim3d sdof --params P`: thesis_2002 reduces to Table 2.1 (same rows as Table 2.1's
    # values given as options); the friction machine is answered by the describing function, stuck at
    # 100 rpm (m_u omega^2 = 77 N < 4 F_C / pi = 185 N) and with c_eq at its own amplitude at 180 rpm.
    import json
    import subprocess
    import sys

    def cli(*args):
        out = subprocess.run(
            [sys.executable, "-m", "washsim3d", "sdof", "--speeds-rpm", "100,180,1000", *args, "--json"],
            capture_output=True, text=True, timeout=600, check=False,
        )  # fmt: skip
        assert out.returncode == 0, out.stderr
        return json.loads(out.stdout)

    table_2_1 = ("--mass", "61", "--stiffness", "16000", "--damping", "515", "--unbalance", "0.7")
    table_2_1 += ("--mu", "0.4", "--machine-mass", "77")
    for reduced, table in zip(
        cli("--params", "thesis_2002"), cli("--params", "thesis_2002", *table_2_1), strict=True
    ):
        assert reduced.pop("machine") == "thesis_2002 (SDOF reduction)"
        assert table.pop("machine").startswith(
            "thesis_2002 (SDOF reduction) with --mass 61, --stiffness 16000"
        )
        assert reduced == pytest.approx(table, rel=1e-9)
    sets = [x for path, value in FRICTION.items() for x in ("--set", f"{path}={value}")]
    rows = cli("--params", "thesis_2002", *sets)
    assert [r["stuck"] for r in rows] == [True, False, False]
    assert rows[0]["f_ver_n"] == pytest.approx(0.7 * (100 * sdof.RPM) ** 2)
    p = friction_machine().to_sdof()
    # the describing function's fixed point: c_eq = c + 4 F_C / (pi omega X) at its own X
    omega = 180 * sdof.RPM
    fixed_point = p.damping + 4.0 * p.damper_friction / (math.pi * omega * rows[1]["amplitude_m"])
    assert rows[1]["equivalent_damping_ns_per_m"] == pytest.approx(fixed_point, rel=1e-9)
    assert rows[2]["amplitude_m"] == pytest.approx(sdof.friction_steady(1000 * sdof.RPM, p).amplitude_m)

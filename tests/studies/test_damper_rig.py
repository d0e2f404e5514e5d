"""The damper rig: the 3D machine's own damper under a sinusoidal stroke (issue 14, item 7).

Reference: thesis eq. 2.1 under x = X sin(omega t): the loop's area is exactly
4 F_c X + pi c omega X^2 (Coulomb part 4 F_c X, viscous part pi c omega X^2), and the
force at the stroke's centre is F_c + c omega X."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import pytest

from washsim3d.machine.dampers import mr_loop, mr_parameter_set
from washsim3d.machine.parameter_sets import thesis_2002
from washsim3d.quantities import override
from washsim3d.studies.rigs import damper_loop

FRICTION = override(
    thesis_2002(),
    {
        "suspension.damper_kind": "friction",
        "suspension.damper_friction": 80.0,
        "suspension.damper_damping": 30.0,
    },
)


@pytest.mark.parametrize(("amplitude_m", "freq_hz"), [(0.005, 1.0), (0.01, 2.5), (0.02, 5.0), (0.02, 1.0)])
def test_friction_damper_energy_per_cycle_is_eq_2_1(amplitude_m, freq_hz):
    # MuJoCo's tendon frictionloss (soft stiction, solref 2 ms) plus tendon damping. The
    # issue's bound is 2 %; 0.5 % here: the regularisation costs 0.1 % of the Coulomb energy
    # (mjcf/washer/README.md) and the loop is summed over exactly one period (measured
    # <= 0.03 %), so a doubled regularisation loss or a missing viscous part would fail.
    r = damper_loop(FRICTION, kind="friction", amplitude_m=amplitude_m, freq_hz=freq_hz)
    omega = 2 * math.pi * freq_hz
    expected = 4 * 80.0 * amplitude_m + math.pi * 30.0 * omega * amplitude_m**2
    assert (r["friction_n"], r["damping_ns_per_m"]) == (80.0, 30.0)
    assert r["energy_expected_j"] == pytest.approx(expected, rel=1e-12)
    assert r["energy_j"] == pytest.approx(expected, rel=5e-3)
    # F at the stroke's centre (v = omega X): F_c + c omega X, symmetric
    assert r["f_max_n"] == pytest.approx(80.0 + 30.0 * omega * amplitude_m, rel=5e-3)
    assert r["f_min_n"] == pytest.approx(-r["f_max_n"], rel=5e-3)


def test_viscous_and_bingham_dampers_energy_per_cycle():
    # Viscous: pi c omega X^2 with the thesis_2002 damper (343.33 N s/m); Bingham (eq. 4.3)
    # at 1 V: F_c = 13.5 + 67.1 V, c = 315 + 52.5 V written into the tendon by the element
    # step each step. Same 0.5 % reasoning as the friction damper (measured 1e-5).
    viscous = damper_loop(thesis_2002(), kind="viscous", amplitude_m=0.01, freq_hz=2.5)
    c = thesis_2002().suspension.damper_damping
    assert viscous["energy_j"] == pytest.approx(math.pi * c * 2 * math.pi * 2.5 * 0.01**2, rel=5e-3)
    assert viscous["friction_n"] == 0.0
    bingham = damper_loop(thesis_2002(), kind="bingham", amplitude_m=0.01, freq_hz=2.5, volts=1.0)
    assert (bingham["friction_n"], bingham["damping_ns_per_m"]) == pytest.approx((80.6, 367.5))
    assert bingham["energy_j"] == pytest.approx(bingham["energy_expected_j"], rel=5e-3)


@pytest.mark.parametrize("volts", [0.0, 2.25])
def test_mr_damper_in_the_machine_draws_the_mr_loop(volts):
    # The compiled element step's Spencer damper against the law alone (mr-loop, the
    # machine's damper_mr_set) at the thesis's 2.5 Hz, 1.5 cm test (Fig. 4.7): same loop.
    # 0.5 %: the element step holds the stroke rate at a step's start, mr-loop the interval's
    # mean rate, at 0.5 vs 0.1 ms (measured 0.05 % in energy, 0.05 % in peak force).
    r = damper_loop(thesis_2002(), kind="mr", amplitude_m=0.015, freq_hz=2.5, volts=volts)
    law = mr_loop(mr_parameter_set(thesis_2002().suspension.damper_mr_set), volts=volts)
    last = law.time >= law.time[-1] - 1 / 2.5
    assert r["energy_j"] == pytest.approx(law.energy_per_cycle(2.5), rel=5e-3)
    assert r["f_max_n"] == pytest.approx(float(law.force[last].max()), rel=5e-3)
    assert r["f_min_n"] == pytest.approx(float(law.force[last].min()), rel=5e-3)
    assert r["friction_n"] is None and "energy_expected_j" not in r


def test_rig_damper_cli_json_keys_and_bad_kind():
    args = [
        sys.executable,
        "-m",
        "washsim3d",
        "rig",
        "damper",
        "--damper",
        "friction",
        "--amplitude-m",
        "0.01",
        "--params",  # rigid dampers without a free stroke: a closed form to match
        "thesis_2002",
    ]
    out = subprocess.run(
        [*args, "--freq-hz", "2", "--set", "suspension.damper_friction=80", "--json"],
        capture_output=True, text=True, timeout=600, check=False,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    row = json.loads(out.stdout)
    keys = {"energy_j", "f_max_n", "f_min_n", "friction_n", "damping_ns_per_m", "energy_expected_j"}
    assert keys <= set(row)
    assert row["energy_j"] == pytest.approx(row["energy_expected_j"], rel=5e-3)
    bad = subprocess.run(
        [*args[:5], "--damper", "magic"], capture_output=True, text=True, timeout=600, check=False
    )
    assert bad.returncode == 2 and "--damper" in bad.stderr and "magic" in bad.stderr

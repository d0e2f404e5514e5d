"""Bumpers: the tub stopped by the cabinet, with a known law (washsim3d.studies.rigs, issue 13)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from washsim3d.machine import geometry, names
from washsim3d.machine.parameter_sets import thesis_2002
from washsim3d.studies import rigs

WALK_STEP_S = 0.000125  # the walk studies' physics step (the machine's is 0.5 ms)


def _at_step(timestep: float):  # noqa: ANN202
    p = thesis_2002()
    return replace(p, physics=replace(p.physics, timestep=timestep))


@pytest.mark.parametrize("speed", [0.1, 0.3, 0.5])
@pytest.mark.parametrize("timestep", [0.0005, WALK_STEP_S])
def test_impact_rig_restitution_impulse_and_penetration(speed, timestep):
    # Reference: the tub (m_eff = M, its pads ride on it) launched squarely at the back
    # wall at v0 rebounds at e v0 and takes the impulse m_eff v0 (1 + e).
    # +-0.05 on e: a spring-dashpot pad releases the wall when its force, not its
    # deflection, returns to zero, which raises e = 0.7 to 0.718 (exact, Kelvin-Voigt);
    # the step adds < 0.01 (measured 0.717-0.727). 3 % on the impulse: that e bias alone
    # is +1.1 % (measured +1.0 to +1.6 %). The pad's contact depth is its compression
    # (the law is the contact's), within its 5 mm thickness.
    r = rigs.bumper_impact(_at_step(timestep), speed_m_s=speed)
    assert r["bumpers"] == 8
    assert r["restitution"] == pytest.approx(r["restitution_specified"], abs=0.05)
    assert r["impulse_ns"] == pytest.approx(r["impulse_expected_ns"], rel=0.03)
    assert r["penetration_m"] < thesis_2002().bumpers.thickness
    # the element step's integral of the pads' forces is the tub's momentum change (the
    # strikes' impulses in summary.json are this integral): within 0.5 %
    assert r["impulse_ns"] == pytest.approx(r["momentum_change_ns"], rel=0.005)
    # the pads stay within their 5 mm thickness
    assert r["deflection_m"] < thesis_2002().bumpers.thickness


@pytest.mark.parametrize("timestep", [0.0005, WALK_STEP_S])
def test_static_rig_deflects_f_over_k(timestep):
    # The bumper law: 500 N on each of the 4 top pads rests at F / k = 2.5 mm; within
    # 5 % (issue 13) both for the pad's own compression and for the tub's travel past
    # touching (measured -0.1 %: the contact's static force is the law over 1 - d, d the
    # pads' impedance 0.001).
    r = rigs.bumper_static(_at_step(timestep), force_n=500.0)
    assert r["deflection_m"] == pytest.approx(r["deflection_expected_m"], rel=0.05)
    assert r["deflection_max_m"] == pytest.approx(r["deflection_expected_m"], rel=0.05)
    assert r["travel_m"] == pytest.approx(r["deflection_expected_m"], rel=0.05)
    assert abs(r["velocity_m_s"]) < 1e-3  # at rest


def test_free_clearance_comes_from_the_geometry():
    # Each pad's gap is the tub's clearance to its wall's inner face less the pad's
    # thickness: rear rim 15 mm (tub rear at -0.28 m, face at -0.295 m), top counterweight
    # 20 mm (top at 0.82 m, face at 0.84 m).
    p = thesis_2002()
    gaps = geometry.bumper_free_clearance(p)
    t = p.bumpers.thickness
    assert gaps["bumper_back_0"] == pytest.approx(0.015 - t, abs=1e-12)
    assert gaps["bumper_top_0"] == pytest.approx(0.020 - t, abs=1e-12)
    assert gaps["bumper_left_rear"] == pytest.approx(0.035 - t, abs=1e-12)
    assert set(gaps) == set(names.BUMPERS)
    home = {"tub_displacement_m": np.zeros((1, 3)), "tub_rotation_rad": np.zeros((1, 3))}
    walls = geometry.wall_clearances(home, p)[0]
    assert walls[names.WALLS.index("cabinet_back")] == pytest.approx(0.015, abs=1e-12)
    assert walls[names.WALLS.index("cabinet_top")] == pytest.approx(0.020, abs=1e-12)


def test_live_wall_clearances_equal_the_trajectory_function():
    # The watchdog's per-sample WallClearances is the same geometry as wall_clearances
    # (quaternion rotation of the outline): equal to rounding (1e-12 m) over random poses up
    # to 0.1 rad and 40 mm, the range a tub reaches before it strikes.
    p = thesis_2002()
    rng = np.random.default_rng(3)
    disp, rot = rng.uniform(-0.04, 0.04, (50, 3)), rng.uniform(-0.1, 0.1, (50, 3))
    reference = geometry.wall_clearances({"tub_displacement_m": disp, "tub_rotation_rad": rot}, p)
    live = geometry.WallClearances(p)
    quats = geometry.rotvec_to_quat(rot)
    np.testing.assert_allclose([live(d, q) for d, q in zip(disp, quats, strict=True)], reference, atol=1e-12)


def test_rig_cli_json(capsys):
    import json

    from washsim3d.cli import main

    main(["rig", "bumper", "--speed-m-s", "0.2", "--json"])
    out = json.loads(capsys.readouterr().out)
    for key in (
        "speed_m_s",
        "restitution",
        "restitution_specified",
        "impulse_ns",
        "impulse_expected_ns",
        "penetration_m",
        "peak_force_n",
    ):
        assert key in out
    assert out["speed_m_s"] == 0.2

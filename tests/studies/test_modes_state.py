"""Modes in the states the machine is really in (issue 22, item 2): ``modes --state stuck``
holds the friction dampers at their home length (tendon equality constraints), which is
where the plateau's walk comes from (credibility review sections 0-1)."""

from __future__ import annotations

import json

import mujoco
import numpy as np
import pytest

from washsim3d import cli
from washsim3d.machine.model import Constraints, build_model
from washsim3d.machine.parameter_sets import parameter_set
from washsim3d.studies.modes import modes

REVIEW_HZ, REVIEW_ZETA = 1.645, 0.070
"""The stuck-state yaw + lateral-sway mode of thesis_2002_friction (credibility review section 1:
1.645 Hz = 98.7 rpm, zeta 0.070), found there by the describing function at a 0.5 mm stroke."""


def _near(found, hz):  # noqa: ANN001, ANN202
    return min(found, key=lambda m: abs(m.freq_hz - hz))


def test_stuck_dampers_are_held_at_home_and_home_stays_an_equilibrium():
    """friction_stuck adds one tendon equality per friction damper, removes its friction, and
    home needs no constraint force: the machine is at rest there (qacc below 0.1 m/s^2, the
    unconstrained home's own residual: its cabinet settles on soft feet to ~1e-2)."""
    params = parameter_set("thesis_2002_friction")
    stuck = build_model(params, constraints=Constraints(drum_locked=True, friction_stuck=True))
    assert sorted(stuck.equality(i).name for i in range(stuck.neq)) == [
        "damper_left_stuck",
        "damper_right_stuck",
    ]
    for name in ("damper_left", "damper_right"):
        assert stuck.tendon_frictionloss[stuck.tendon(name).id] == 0.0
    assert stuck.tendon_frictionloss[stuck.tendon("bellows_top").id] > 0  # the gasket is not held
    data = mujoco.MjData(stuck)
    mujoco.mj_resetDataKeyframe(stuck, data, 0)
    mujoco.mj_forward(stuck, data)
    assert np.abs(data.qacc).max() < 0.1
    eq_rows = data.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY
    assert np.abs(data.efc_pos[eq_rows]).max() < 1e-9  # at its home length to round-off


def test_stuck_state_at_the_reviews_linearisation_is_the_reviews_mode():
    """With the gasket linearised as the review did (0.5 mm stroke), the rigid-link stuck state
    gives the review's yaw + lateral-sway mode: 1.645 Hz within 1 % and zeta 0.070 within 15 %.
    Why: the review's dampers were not rigid but a 0.5 mm describing function (c_eq ~ 1.7e4
    N s/m, nearly rigid), so the frequency agrees closely and the damping, which that huge
    c_eq's residual motion adds to, less closely (measured: 1.645 Hz, zeta 0.066)."""
    found = modes(parameter_set("thesis_2002_friction"), state="stuck", stroke_m=0.0005, max_freq_hz=10.0)
    mode = _near(found, REVIEW_HZ)
    assert mode.freq_hz == pytest.approx(REVIEW_HZ, rel=0.01)
    assert mode.damping_ratio == pytest.approx(REVIEW_ZETA, rel=0.15)
    assert "yaw" in mode.label and "lateral sway" in mode.label
    assert all(m.state == "stuck" for m in found)


def test_stuck_state_at_the_default_stroke_keeps_the_mode_near_the_plateau():
    """At the default stroke (the gasket linearised at the resonance stroke, 20.7 mm, as the
    tub's 21 mm lateral motion at 100 rpm strokes it) the same mode stays within 5 % of the
    review's 98.7 rpm (the gasket's damping only, no stiffness, changes), and its damping is
    below the review's: the review's 0.07 came partly from the gasket at 0.5 mm (measured
    1.597 Hz, zeta 0.027). Both within 20 % of the 100 rpm plateau (the check's rule)."""
    found = modes(parameter_set("thesis_2002_friction"), state="stuck", max_freq_hz=10.0)
    mode = _near(found, REVIEW_HZ)
    assert mode.freq_hz == pytest.approx(REVIEW_HZ, rel=0.05)
    assert "yaw" in mode.label
    assert mode.damping_ratio < REVIEW_ZETA
    assert abs(mode.freq_hz * 60 - 100.0) / 100.0 < 0.2


def test_a_viscous_machine_has_nothing_to_stick():
    """thesis_2002 (viscous dampers, no gasket friction): both states are the same model, so
    the same modes to round-off (1e-9 relative)."""
    params = parameter_set("thesis_2002")
    describing = modes(params, max_freq_hz=10.0)
    stuck = modes(params, state="stuck", max_freq_hz=10.0)
    assert len(describing) == len(stuck)
    for a, b in zip(describing, stuck, strict=True):
        assert b.freq_hz == pytest.approx(a.freq_hz, rel=1e-9)
        assert b.damping_ratio == pytest.approx(a.damping_ratio, rel=1e-9, abs=1e-12)


def test_turkay_struts_and_side_damper_are_held():
    """turkay_1995: the four friction struts and the side damper stick too (Tuerkay et al. 1995,
    44 N struts, 99 N side damper): each gets its equality constraint."""
    params = parameter_set("turkay_1995")
    model = build_model(params, constraints=Constraints(drum_locked=True, friction_stuck=True))
    held = {model.equality(i).name for i in range(model.neq)}
    assert {f"{s}_stuck" for s in ("spring_front_left", "spring_rear_right", "side_damper")} <= held


def test_modes_json_rows_carry_their_state(capsys):
    """Every ``modes --json`` row has ``state``; the printed table names it."""
    for state in ("describing", "stuck"):
        assert cli.main(["modes", "--params", "thesis_2002_friction", "--state", state, "--json"]) == 0
        rows = json.loads(capsys.readouterr().out)
        assert rows and all(r["state"] == state for r in rows)
        assert cli.main(["modes", "--params", "thesis_2002_friction", "--state", state]) == 0
        first, second = capsys.readouterr().out.splitlines()[:2]
        assert first == "machine: thesis_2002_friction" and second.startswith(f"state {state}")


def test_a_bad_state_is_refused_in_one_line(capsys):
    assert cli.main(["modes", "--state", "sliding"]) == cli.EXIT_INPUT
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--state = 'sliding'" in err[0] and "describing" in err[0]


def test_modes_refuse_a_laundry_load_naming_the_field():
    # the lumps lie loose at rest: there is no equilibrium of theirs to linearise about
    from washsim3d.errors import InputError
    from washsim3d.machine.parameter_sets import thesis_2002_designed
    from washsim3d.quantities import override

    with pytest.raises(InputError) as err:
        modes(override(thesis_2002_designed(), {"load.model": "laundry"}))
    assert err.value.field == "load.model" and err.value.value == "laundry"

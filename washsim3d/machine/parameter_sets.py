"""Named machine parameter sets, one function each, named after its source (as PyBaMM's
parameter sets are): :func:`thesis_2002` reduces to the thesis SDOF model (Table 2.1),
:func:`thesis_2002_friction` is the identified thesis machine with dry-friction dampers and
the invented geometry that fails ``washsim3d check``, :func:`thesis_2002_designed` the same
machine laid out to pass it (the main job's), :func:`turkay_1995` the machine of Tuerkay
et al. 1995. :func:`parameter_set` loads one by name (``--params``, the scenario's
``[machine] params``).
"""

from __future__ import annotations

import dataclasses
import math

from washsim3d.errors import InputError
from washsim3d.machine.params import (
    _OURS,
    _TURKAY,
    LoadParams,
    MachineParams,
    SdofParams,
    SuspensionParams,
    TubParams,
)
from washsim3d.quantities import override


def thesis_2002() -> MachineParams:
    """The machine whose reduction is the thesis SDOF (Table 2.1, eq. 2.11, section 2.5).

    M = 61 kg (24 shell + 8 + 10 counterweights + 11 drum + 4.5 balanced + 3.5 unbalance),
    machine 77 kg, m_u = 3.5 kg x 0.2 m = 0.7 kg m, mu = 0.4. The spring rate and damper
    coefficient are derived so that the vertical reduction is k_eq = 16000 N/m and
    c_eq = 515 N s/m exactly: k_s = (k_eq - k_gasket) / 4 and
    c = (c_eq - c_gasket) / (2 cos^2 theta cos^2 psi). Viscous dampers, gasket friction 0.
    """
    target = SdofParams()
    base = SuspensionParams()
    suspension = dataclasses.replace(
        base,
        spring_stiffness=(target.stiffness - base.bellows_vertical_stiffness) / 4.0,
        damper_damping=(target.damping - base.bellows_vertical_damping)
        / (2.0 * base.damper_vertical_cosine**2),
    )
    return MachineParams(name="thesis_2002", suspension=suspension)


FRICTION_DAMPER_VISCOUS = 20.0
"""N s/m per damper: the velocity-dependent part of a dry-friction strut (washsim3d choice,
mjcf/washer/README.md: +25 % of its 80 N Coulomb level at 1 m/s)."""

GASKET_FRICTION = 0.5
"""N per gasket element: rubber hysteresis, loss factor 4 F / (pi k X) = 0.13 at a 10 mm
stroke on a 500 N/m element (rubber 0.1-0.3; washsim3d choice)."""


def resonance_friction(suspension: SuspensionParams, sdof: SdofParams) -> float:
    """Coulomb level F_c per damper (N, along its axis) that gives the suspension the SDOF's
    resonance damping: c_eq = 4 F_v / (pi omega_n X_peak) + the viscous parts = sdof.damping,
    F_v = 2 F_c cos(theta) cos(psi) + the gasket's vertical friction (vertical_friction),
    omega_n and X_peak (eq. 2.5 at its peak) those of ``sdof``. The describing function of
    a Coulomb force at amplitude X (energy 4 F X per cycle = pi c omega X^2; 4 F (X - s) behind
    a free stroke s)."""
    omega, x_peak = sdof.natural_frequency, sdof.peak_amplitude
    viscous = suspension.vertical_damping
    gasket = dataclasses.replace(suspension, damper_friction=0.0).vertical_friction
    # a free stroke s leaves 4 F (X - s) of the 4 F X per cycle (sdof.free_stroke_harmonics),
    # so the friction needed rises by X / (X - s); the gasket's share is lumped as in to_sdof
    free = suspension.vertical_free_stroke if suspension.free_stroke_built else 0.0
    if free >= x_peak:
        raise InputError(
            "suspension.damper_free_stroke",
            suspension.damper_free_stroke,
            f"a free stroke below the resonance stroke ({x_peak * suspension.damper_vertical_cosine:.4g} m)",
        )
    total = (sdof.damping - viscous) * math.pi * omega * x_peak / (4.0 * (1.0 - free / x_peak))
    needed = total - gasket
    if needed <= 0:
        raise InputError(
            "suspension.damper_damping",
            suspension.damper_damping,
            f"viscous parts below the SDOF's {sdof.damping:g} N s/m",
        )
    return needed / (2.0 * suspension.damper_vertical_cosine)


def thesis_2002_friction() -> MachineParams:
    """The thesis machine (same masses, springs and k_eq) with dry-friction dampers, as the
    thesis's machine has (section 2.1, eq. 2.1): each damper a Coulomb level F_c (tendon
    frictionloss, true stiction) plus a small viscous part, and the gasket's rubber
    hysteresis, F_c sized by :func:`resonance_friction` to the SDOF's c_eq = 515 N s/m at
    its resonance (about 80 N per damper), on rubber feet (``cabinet.foot_kind``). Its SDOF
    reduction is not purely viscous."""
    base = thesis_2002()
    target = SdofParams()
    suspension = dataclasses.replace(
        base.suspension,
        damper_kind="friction",
        damper_damping=FRICTION_DAMPER_VISCOUS,
        bellows_friction=GASKET_FRICTION,
    )
    suspension = dataclasses.replace(suspension, damper_friction=resonance_friction(suspension, target))
    # the identified machine stands on rubber feet (a sprung, damped pad over a stiff
    # contact, cabinet.foot_*): its walk converges at a 0.25 ms step where the soft-contact
    # feet need 0.125 ms (docs/topics/physics-step.md)
    cabinet = dataclasses.replace(base.cabinet, foot_kind="rubber")
    return dataclasses.replace(base, name="thesis_2002_friction", suspension=suspension, cabinet=cabinet)


DESIGNED_CHANGES = {
    # hanging springs, nearly vertical, 0.21 m: the pendulum modes (sway, fore-aft, yaw)
    # between the 52 rpm tumble and the 100 rpm distribution, where the unbalance force is
    # small, and pitch and roll above 120 rpm, so the horizontal suspension isolates from the
    # plateau on (the thesis's F_hor = F_ver / 4 premise)
    "suspension.spring_length": 0.21,
    "suspension.spring_angle": math.radians(3.5),
    "suspension.spring_front_x": 0.135,
    "suspension.spring_rear_x": -0.135,
    "suspension.spring_y": 0.125,
    # friction dampers leaning 20 deg inwards, on rubber bushes, with an 8 mm free stroke: free
    # at the spin's strokes, engaged at the resonances'
    "suspension.damper_angle": math.radians(-20.0),
    "suspension.damper_length": 0.17,
    "suspension.damper_bush_stiffness": 1.0e5,
    "suspension.damper_free_stroke": 0.008,
    # the lateral friction damper on the tub's lower right, behind the centre of mass
    "suspension.side_damper_friction": 44.0,
    "suspension.side_damper_x": -0.16,
    "suspension.side_damper_z": -0.10,
    # the gasket: radial 525 N/m, tangential 230 N/m per element (yaw below 80 rpm) and 2 N of
    # rubber hysteresis per element (the loss that does not grow with speed, as viscous does)
    "suspension.bellows_stiffness": 525.0,
    "suspension.bellows_tangential_stiffness": 230.0,
    "suspension.bellows_friction": 2.0,
    "tub.center_x": 0.0,
    "tub.center_z": 0.44,
    "tub.radius": 0.25,
    "drum.radius": 0.235,
}
"""What :func:`thesis_2002_designed` changes from :func:`thesis_2002_friction`: the invented
geometry and the invented component levels only, each value's reason in mjcf/washer/README.md
("The designed machine")."""


def thesis_2002_designed() -> MachineParams:
    """The thesis machine as an appliance engineer would lay it out (issue 22): the masses,
    k_eq = 16000 N/m and the resonance damping of :func:`thesis_2002_friction` (dry-friction
    dampers sized to c_eq = 515 N s/m at the SDOF resonance for the rated 0.7 kg m), on its
    rubber feet, with what the thesis leaves open re-derived (:data:`DESIGNED_CHANGES`) so that
    ``washsim3d check`` holds and the horizontal suspension isolates from the distribution
    speed on, as the thesis's F_hor = F_ver / 4 assumes: near-vertical 0.21 m top springs
    (sway, fore-aft and, with a softer gasket, yaw between the 52 rpm tumble and the 100 rpm
    distribution; pitch and roll above 120 rpm), friction dampers 20 deg inwards on rubber
    bushes with an 8 mm free stroke (free at the spin's strokes, engaged at the resonances'),
    a 44 N lateral friction damper behind the centre of mass, rubber hysteresis in the gasket,
    the tub centred fore and aft, 60 mm lower and of radius 0.25 m (every clearance >= 40 mm
    against the rated unbalance's resonance amplitude + 5 mm). The spring rate is derived so
    the vertical reduction stays k_eq (the springs' lean and tension share included), the
    friction so that c_eq stays 515 N s/m with the free stroke's 1 - s / X. Each value's reason
    is in mjcf/washer/README.md ("The designed machine")."""
    base = override(thesis_2002_friction(), DESIGNED_CHANGES)
    target = SdofParams()
    s = base.suspension
    weight = base.suspended_mass * base.physics.gravity
    share = s.bellows_vertical_stiffness + s.spring_geometric_vertical_stiffness(weight)
    s = dataclasses.replace(
        s, spring_stiffness=(target.stiffness - share) / (4.0 * math.cos(s.spring_angle) ** 2)
    )
    s = dataclasses.replace(s, damper_friction=resonance_friction(s, target))
    return dataclasses.replace(base, name="thesis_2002_designed", suspension=s)


def turkay_1995() -> MachineParams:
    """The machine of Tuerkay, Kiray, Tugcu and Suemer 1995 (MSSP 9(4) 359-377).

    Published: suspended tub + drum + motor M = 59.7 kg; four dry-friction struts with
    helical springs of 3099 N/m and 44 N friction each, each bolted on a plastic mount of
    81 N m/rad about x and y; a 99 N dry-friction damper on the tub's right; a plastic
    bellows; the cabinet on four plastic feet. Ours (not in what we have of the paper),
    each with its reason in mjcf/washer/README.md: the geometry (struts under the tub at
    x = +/-0.15, y = +/-0.18 m, 0.22 m long; the side damper), the split of M (24 shell,
    8 + 11.7 counterweights, 11 drum, 4 balanced laundry, 1 kg unbalance), the unbalance's
    radius (0.22 m, the laundry's), the cabinet (16 kg, 0.60 x 0.60 x 0.85 m, the thesis
    machine's: a European front-loader of the same years), the bellows (the thesis
    machine's linear-plus-cubic elements; Tuerkay's is an 8th-order fit we lack). No
    viscous dampers: the struts' friction and the side damper are its dampers.
    """
    suspension = dataclasses.replace(
        SuspensionParams(),
        spring_mount="bottom",
        spring_stiffness=3099.0,
        spring_friction=44.0,
        strut_mount_stiffness=81.0,
        spring_front_x=0.15,
        spring_rear_x=-0.15,
        spring_y=0.18,
        spring_length=0.22,
        damper_damping=0.0,
        side_damper_friction=99.0,
    )
    return MachineParams(
        name="turkay_1995",
        tub=dataclasses.replace(TubParams(), counterweight_top_mass=11.7),
        load=dataclasses.replace(LoadParams(), balanced_mass=4.0, unbalance_mass=1.0, unbalance_radius=0.22),
        suspension=suspension,
    )


TURKAY_1995_SOURCES = {
    "suspended mass M = 59.7 kg": _TURKAY + " (tub, drum and motor)",
    "suspension.spring_mount": _TURKAY + " (four shock absorbers on the cabinet base)",
    "suspension.spring_stiffness": _TURKAY + " (3099 N/m)",
    "suspension.spring_friction": _TURKAY + " (44 N nominal, ambient temperature)",
    "suspension.strut_mount_stiffness": _TURKAY + " (81 N m/rad about x and y)",
    "suspension.side_damper_friction": _TURKAY + " (99 N, right-hand side of the tub)",
    "suspension.damper_damping": _TURKAY + " (no viscous damper: 0)",
    "suspension.spring_front_x": _OURS,
    "suspension.spring_rear_x": _OURS,
    "suspension.spring_y": _OURS,
    "suspension.spring_length": _OURS,
    "tub.counterweight_top_mass": _OURS + " (the rest of M = 59.7 kg)",
    "load.balanced_mass": _OURS + " (5 kg rated load of the time, 1 kg of it unbalanced)",
    "load.unbalance_mass": _OURS,
    "load.unbalance_radius": _OURS + " (the laundry shell's radius)",
}
"""Where each value :func:`turkay_1995` changes from the field defaults comes from (the
fields' own ``source`` metadata names the thesis machine's reasons)."""


PARAMETER_SETS = {
    "thesis_2002": thesis_2002,
    "thesis_2002_friction": thesis_2002_friction,
    "thesis_2002_designed": thesis_2002_designed,
    "turkay_1995": turkay_1995,
}


def parameter_set(name: str) -> MachineParams:
    """A named parameter set; unknown names get an :class:`InputError`."""
    if name not in PARAMETER_SETS:
        raise InputError("params", name, "one of " + ", ".join(sorted(PARAMETER_SETS)))
    return PARAMETER_SETS[name]()

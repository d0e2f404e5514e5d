"""Modal analysis of the suspension: linearise at equilibrium with the drum locked.

A spinning unbalance is periodic, not time-invariant, so the drum is welded to the tub
(REFERENCES.md). ``mjd_transitionFD`` gives the discrete transition matrix at home; its
eigenvalues mapped to continuous time give natural frequencies and damping ratios, and
the position part of each eigenvector the mode shape over the named DOFs.

Dry friction (the friction dampers' and the gasket's tendon ``frictionloss``) is a
constraint, which a finite-difference linearisation at rest sees as stuck. Each friction
element is therefore replaced by its describing-function equivalent
c = 4 F / (pi omega X_s) along its axis (energy 4 F X_s per cycle at stroke amplitude X_s),
at one stated stroke amplitude X_s (``stroke_m``, default :func:`resonance_stroke`) and at
each mode's own frequency omega, iterated until the frequency settles.

Two states (``state``): ``describing`` linearises every friction element so; ``stuck`` is the
machine while the elements that stick at small strokes do (the friction dampers, and
turkay_1995's friction struts and side damper): each held as a rigid link at its home length
(``Constraints(friction_stuck=True)``, a tendon equality constraint; a stiff spring instead
would wreck the finite-difference linearisation), the gasket still linearised at ``stroke_m``
(its 0.5 N is rubber hysteresis, not a slip joint, and any tub motion overcomes it). At a
plateau speed below the resonance the dampers stroke millimetres and stick most of each
cycle (credibility review section 1: 4.0 / 0.3 mm at 100 rpm, stuck 34 / 74 % of the time),
so the stuck state's modes are the ones the plateau can excite.

A friction damper with a free stroke s (``suspension.damper_free_stroke``) dissipates
4 F (X - s) per cycle: the describing state scales its equivalent by 1 - s / X_s (its
free-stroke joint locked, ``Constraints.free_stroke_locked``); held in the stuck state, it
moves freely within s and carries nothing, which is what the machine is at small strokes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import mujoco
import numpy as np

from washsim3d.errors import InputError
from washsim3d.machine import names
from washsim3d.machine.model import Constraints, build_model
from washsim3d.machine.params import MachineParams

STATES = ("describing", "stuck")
"""The states ``modes`` linearises in (module docstring)."""

CHARACTERISTIC_LENGTH = 0.3
"""m: rotations are compared with translations as the motion they cause at about the tub
radius, so that a label says which motion is largest where the clearance is."""

_WORDS = {
    "tub_x": "tub fore-aft",
    "tub_y": "tub lateral sway",
    "tub_z": "tub vertical bounce",
    "tub_roll": "tub roll (about the drum axis)",
    "tub_pitch": "tub pitch",
    "tub_yaw": "tub yaw",
    "cabinet_x": "cabinet fore-aft on its feet",
    "cabinet_y": "cabinet lateral on its feet",
    "cabinet_z": "cabinet vertical on its feet",
    "cabinet_roll": "cabinet side-to-side rocking",
    "cabinet_pitch": "cabinet front-to-back rocking",
    "cabinet_yaw": "cabinet yaw on its feet",
    "damper_left_bush_slide": "left damper on its bushes",
    "damper_right_bush_slide": "right damper on its bushes",
    "damper_left_free_stroke": "left damper's free stroke",
    "damper_right_free_stroke": "right damper's free stroke",
}


@dataclass(frozen=True)
class Mode:
    """One vibration mode: undamped natural frequency |lambda|/2pi (Hz), damping ratio,
    words, and shape per DOF name. A real root (the cabinet on its critically damped
    feet) is listed as "overdamped ..." with damping ratio 1 and its decay rate in Hz.

    ``shape`` holds the real part of the eigenvector's position components, scaled so the
    largest (rotations weighted by CHARACTERISTIC_LENGTH) is 1; translations in m per
    unit, rotations in rad per unit. ``stroke_m``: the stroke amplitude X_s at which the
    friction elements were linearised (m, along each element's axis); ``state``: "describing"
    or "stuck" (:data:`STATES`).
    """

    freq_hz: float
    damping_ratio: float
    label: str
    shape: dict[str, float]
    stroke_m: float = 0.0
    state: str = "describing"

    def as_dict(self) -> dict[str, object]:
        return {
            "freq_hz": self.freq_hz,
            "damping_ratio": self.damping_ratio,
            "label": self.label,
            "shape": self.shape,
            "stroke_m": self.stroke_m,
            "state": self.state,
        }


def dof_names(model: mujoco.MjModel) -> list[str]:
    """Name of each DOF of a washer model (free/ball joints split into axes)."""
    out = [""] * model.nv
    rot = ("roll", "pitch", "yaw")
    for j in range(model.njnt):
        name, adr, kind = model.joint(j).name, int(model.jnt_dofadr[j]), int(model.jnt_type[j])
        if kind == mujoco.mjtJoint.mjJNT_FREE:
            for k, axis in enumerate(("x", "y", "z", *rot)):
                out[adr + k] = f"cabinet_{axis}"
        elif kind == mujoco.mjtJoint.mjJNT_BALL:
            for k, axis in enumerate(rot):
                out[adr + k] = f"tub_{axis}"
        else:
            out[adr] = name
    return out


def resonance_stroke(params: MachineParams) -> float:
    """A damper's axial stroke amplitude at the SDOF resonance, m: X |d_z|, X the peak of
    eq. 2.5 for the machine's reduction with its friction as the describing-function
    equivalent c = c_v + 4 F_v / (pi omega_n X) (F_v: ``vertical_friction``), solved for
    X self-consistently (bisection; unique, since X - X_peak(X) rises with X). For a
    viscous machine it is the plain SDOF peak times |d_z|."""
    sdof = params.to_sdof()
    s = params.suspension
    friction = s.vertical_friction

    def peak(x: float) -> float:
        damping = sdof.damping + 4.0 * friction * _engaged(x, sdof.damper_free_stroke) / (
            math.pi * sdof.natural_frequency * x
        )
        return replace(sdof, damping=damping).peak_amplitude

    if friction <= 0:
        return sdof.peak_amplitude * s.damper_vertical_cosine
    # at large X the friction's share vanishes: the viscous peak bounds X from above (with
    # no viscous part a friction-damped resonance is unbounded, Den Hartog 1931)
    high = 2.0 * sdof.peak_amplitude if sdof.damping > 0 else math.inf
    low = 1e-9
    if not math.isfinite(high) or peak(low) <= low:
        raise InputError(
            "suspension.damper_friction",
            s.damper_friction,
            "a friction level with a finite resonance stroke (viscous part > 0, F below the unbalance force)",
        )
    for _ in range(200):
        mid = 0.5 * (low + high)
        low, high = (mid, high) if peak(mid) > mid else (low, mid)
    return 0.5 * (low + high) * s.damper_vertical_cosine


def _engaged(stroke: float, free_stroke: float) -> float:
    """The share 1 - s / X of a friction's describing-function damping that a free stroke s
    leaves at stroke amplitude X (0 for X <= s; sdof.free_stroke_harmonics)."""
    return max(0.0, 1.0 - free_stroke / stroke)


def modes(
    params: MachineParams,
    *,
    constraints: Constraints | None = None,
    max_freq_hz: float = 60.0,
    stroke_m: float | None = None,
    iterations: int = 30,
    state: str = "describing",
) -> list[Mode]:
    """Vibration modes below ``max_freq_hz`` at static equilibrium, ascending in frequency.

    Friction elements (tendon frictionloss) are linearised at the stroke amplitude
    ``stroke_m`` (m along each element's axis; default :func:`resonance_stroke`), each
    mode at its own frequency (fixed-point iteration, at most ``iterations``, to 1e-6
    relative; the mode followed by its shape, MAC). Overdamped roots (the cabinet on its
    feet) keep the start's equivalent, at the SDOF's natural frequency. ``state`` "stuck":
    the sticking elements held at their home length first (module docstring); the rest (the
    gasket) linearised as above."""
    if state not in STATES:
        raise InputError("--state", state, " or ".join(STATES))
    if params.load.laundry:  # lumps free in the drum have no rest to linearise about
        raise InputError(
            "load.model",
            params.load.model,
            '"point" (the modes linearise the machine at rest with its load on the drum wall;'
            " a laundry load's lumps lie loose at rest)",
        )
    constraints = constraints or Constraints(drum_locked=True)
    if state == "stuck":
        # held friction dampers with a free stroke move freely within it: the small-stroke state
        constraints = replace(constraints, friction_stuck=True)
    else:  # sliding friction: its free stroke is in the (1 - s / X) of its equivalent
        constraints = replace(constraints, free_stroke_locked=True)
    stroke = resonance_stroke(params) if stroke_m is None else stroke_m
    if not (math.isfinite(stroke) and stroke > 0):
        raise InputError("--stroke-m", stroke, "a stroke amplitude > 0 m")
    model = build_model(params, constraints=constraints)
    data = mujoco.MjData(model)
    # every tendon with dry friction: dampers, gasket, and (turkay_1995) friction struts and
    # the side damper
    friction = {
        t: float(model.tendon_frictionloss[t])
        for t in range(model.ntendon)
        if model.tendon_frictionloss[t] > 0
    }
    viscous = {t: float(model.tendon_damping[t]) for t in friction}
    for t in friction:
        model.tendon_frictionloss[t] = 0.0

    engaged = {t: 1.0 for t in friction}
    for damper in names.DAMPERS:  # the free stroke is the friction dampers' only
        t = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_TENDON, damper)
        if t in engaged:
            engaged[t] = _engaged(stroke, params.suspension.damper_free_stroke)

    def roots(omega: float) -> list[tuple[complex, np.ndarray]]:
        for t, level in friction.items():
            model.tendon_damping[t] = viscous[t] + 4.0 * level * engaged[t] / (math.pi * omega * stroke)
        return _roots(model, data, max_freq_hz=max_freq_hz)

    # the start: every friction element at its equivalent at the SDOF's natural frequency
    # (where the friction dampers were sized), then each mode iterated at its own
    found = roots(params.to_sdof().natural_frequency if friction else math.inf)
    if friction:
        followed = []
        for lam, vec in found:
            if abs(lam.imag) <= 1e-9:  # overdamped: no oscillation frequency to iterate on
                followed.append((lam, vec))
                continue
            for _ in range(iterations):
                omega = abs(lam)
                lam, vec = max(roots(omega), key=lambda root, v=vec: _mac(root[1], v))
                if abs(abs(lam) - omega) <= 1e-6 * omega:
                    break
            # two starts that converge to one root (near-degenerate modes whose shapes
            # rotate into each other, e.g. at a small stroke where friction dominates) are
            # reported once
            if all(abs(lam - other) > 1e-6 * abs(lam) for other, _ in followed):
                followed.append((lam, vec))
        found = followed
    labels = dof_names(model)
    weight = np.array(
        [CHARACTERISTIC_LENGTH if n.endswith(("roll", "pitch", "yaw")) else 1.0 for n in labels]
    )
    out = []
    nv = model.nv
    for lam, vec in found:
        overdamped = abs(lam.imag) <= 1e-9
        shape = vec[:nv]
        shape = shape * np.exp(-1j * np.angle(shape[np.argmax(np.abs(shape) * weight)]))
        shape = shape.real
        shape = shape / np.max(np.abs(shape) * weight)
        out.append(
            Mode(
                freq_hz=float(abs(lam) / (2 * math.pi)),
                damping_ratio=1.0 if overdamped else float(-lam.real / abs(lam)),
                label=("overdamped " if overdamped else "") + _label(shape * weight, labels),
                shape={n: float(v) for n, v in zip(labels, shape, strict=True)},
                stroke_m=float(stroke),
                state=state,
            )
        )
    return sorted(out, key=lambda m: m.freq_hz)


def _roots(
    model: mujoco.MjModel, data: mujoco.MjData, *, max_freq_hz: float
) -> list[tuple[complex, np.ndarray]]:
    """Continuous-time roots lambda (rad/s) and eigenvectors (2 nv + na,) of the model
    linearised at home, one of each conjugate pair, 0 < |lambda| / 2 pi <= max_freq_hz."""
    mujoco.mj_resetDataKeyframe(model, data, 0)
    mujoco.mj_forward(model, data)
    nv = model.nv
    a = np.zeros((2 * nv + model.na, 2 * nv + model.na))
    mujoco.mjd_transitionFD(model, data, 1e-7, True, a, None, None, None)
    if not np.all(np.isfinite(a)):  # a parameter far out of scale: the step itself blows up
        raise InputError("physics.state", "non-finite", "parameters whose linearisation at home is finite")
    eigvals, eigvecs = np.linalg.eig(a)
    dt = model.opt.timestep
    out = []
    for lam_d, vec in zip(eigvals, eigvecs.T, strict=True):
        if lam_d.imag < -1e-12:  # keep one of each conjugate pair
            continue
        lam = complex(np.log(lam_d.astype(complex)) / dt)
        if abs(lam.imag) <= 1e-9 and lam_d.real <= 0:  # a negative real discrete root is an artefact
            continue
        freq = abs(lam) / (2 * math.pi)
        if freq > max_freq_hz or freq < 1e-6:
            continue
        out.append((lam, vec))
    return out


def _mac(a: np.ndarray, b: np.ndarray) -> float:
    """Modal assurance criterion |a^H b|^2 / (|a|^2 |b|^2) of two (complex) state vectors."""
    return float(abs(np.vdot(a, b)) ** 2 / (np.vdot(a, a).real * np.vdot(b, b).real))


def _label(weighted: np.ndarray, labels: list[str]) -> str:
    """Words for a weighted shape. Tub DOFs are relative to the cabinet, so a mode in which
    the cabinet moves at least half as much as the largest component is a cabinet mode."""
    magnitude = np.abs(weighted)
    cabinet = [i for i, n in enumerate(labels) if n.startswith("cabinet")]
    pool = cabinet if cabinet and magnitude[cabinet].max() >= 0.5 * magnitude.max() else range(len(labels))
    order = sorted(pool, key=lambda i: -magnitude[i])
    words = [_WORDS.get(labels[order[0]], labels[order[0]])]
    if len(order) > 1 and magnitude[order[1]] > 0.4 * magnitude[order[0]]:
        second = _WORDS.get(labels[order[1]], labels[order[1]])
        words.append(second.removeprefix("tub ").removeprefix("cabinet "))
    return " + ".join(words)


def vertical_bounce(found: list[Mode]) -> Mode:
    """The mode whose largest component is the tub's vertical translation."""
    bounce = [m for m in found if m.label.startswith(_WORDS["tub_z"])]
    if not bounce:
        raise LookupError("no mode dominated by tub_z")
    return bounce[0]


def table(found: list[Mode]) -> list[str]:
    """The lines ``washsim3d modes`` prints (Hz, rpm, damping ratio, label), after the
    state and the stroke amplitude at which friction elements were linearised."""
    stroke = found[0].stroke_m if found else 0.0
    state = found[0].state if found else "describing"
    head = (
        "state stuck: friction dampers (free within a free stroke), struts and side damper held at"
        " their home length; the rest"
        if state == "stuck"
        else "state describing: every friction element"
    )
    lines = [
        f"{head} linearised at stroke X_s = {stroke * 1e3:.2f} mm (c = 4 F / (pi omega X_s), per mode)",
        f"{'f [Hz]':>8} {'rpm':>7} {'zeta':>6}  mode",
    ]
    return lines + [
        f"{m.freq_hz:8.3f} {m.freq_hz * 60:7.1f} {m.damping_ratio:6.3f}  {m.label}" for m in found
    ]

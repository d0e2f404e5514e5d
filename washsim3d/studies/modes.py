"""Modal analysis of the suspension: linearise at equilibrium with the drum locked.

A spinning unbalance is periodic, not time-invariant, so the drum is welded to the tub
(REFERENCES.md). ``mjd_transitionFD`` gives the discrete transition matrix at home; its
eigenvalues mapped to continuous time give natural frequencies and damping ratios, and
the position part of each eigenvector the mode shape over the named DOFs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from washsim3d.errors import InputError
from washsim3d.machine.model import Constraints, build_model
from washsim3d.machine.params import MachineParams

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
}


@dataclass(frozen=True)
class Mode:
    """One vibration mode: undamped natural frequency |lambda|/2pi (Hz), damping ratio,
    words, and shape per DOF name. A real root (the cabinet on its critically damped
    feet) is listed as "overdamped ..." with damping ratio 1 and its decay rate in Hz.

    ``shape`` holds the real part of the eigenvector's position components, scaled so the
    largest (rotations weighted by CHARACTERISTIC_LENGTH) is 1; translations in m per
    unit, rotations in rad per unit.
    """

    freq_hz: float
    damping_ratio: float
    label: str
    shape: dict[str, float]

    def as_dict(self) -> dict[str, object]:
        return {
            "freq_hz": self.freq_hz,
            "damping_ratio": self.damping_ratio,
            "label": self.label,
            "shape": self.shape,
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


def modes(
    params: MachineParams,
    *,
    constraints: Constraints | None = None,
    max_freq_hz: float = 60.0,
) -> list[Mode]:
    """Vibration modes below ``max_freq_hz`` at static equilibrium, ascending in frequency."""
    constraints = constraints or Constraints(drum_locked=True, pads_locked=True)
    model = build_model(params, constraints=constraints)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    mujoco.mj_forward(model, data)
    nv = model.nv
    a = np.zeros((2 * nv + model.na, 2 * nv + model.na))
    mujoco.mjd_transitionFD(model, data, 1e-7, True, a, None, None, None)
    if not np.all(np.isfinite(a)):  # a parameter far out of scale: the step itself blows up
        raise InputError(
            "physics.state", "non-finite", "parameters whose linearisation at home is finite"
        )
    eigvals, eigvecs = np.linalg.eig(a)
    dt = model.opt.timestep
    labels = dof_names(model)
    weight = np.array(
        [CHARACTERISTIC_LENGTH if n.endswith(("roll", "pitch", "yaw")) else 1.0 for n in labels]
    )
    found = []
    for lam_d, vec in zip(eigvals, eigvecs.T, strict=True):
        if lam_d.imag < -1e-12:  # keep one of each conjugate pair
            continue
        lam = np.log(lam_d.astype(complex)) / dt
        overdamped = abs(lam.imag) <= 1e-9
        if overdamped and lam_d.real <= 0:  # a negative real discrete root is a numerical artefact
            continue
        freq = abs(lam) / (2 * math.pi)
        if freq > max_freq_hz or freq < 1e-6:
            continue
        shape = vec[:nv]
        shape = shape * np.exp(-1j * np.angle(shape[np.argmax(np.abs(shape) * weight)]))
        shape = shape.real
        shape = shape / np.max(np.abs(shape) * weight)
        found.append(
            Mode(
                freq_hz=float(freq),
                damping_ratio=1.0 if overdamped else float(-lam.real / abs(lam)),
                label=("overdamped " if overdamped else "") + _label(shape * weight, labels),
                shape={n: float(s) for n, s in zip(labels, shape, strict=True)},
            )
        )
    return sorted(found, key=lambda m: m.freq_hz)


def _label(weighted: np.ndarray, labels: list[str]) -> str:
    """Words for a weighted shape. Tub DOFs are relative to the cabinet, so a mode in which
    the cabinet moves at least half as much as the largest component is a cabinet mode."""
    magnitude = np.abs(weighted)
    cabinet = [i for i, n in enumerate(labels) if n.startswith("cabinet")]
    pool = cabinet if cabinet and magnitude[cabinet].max() >= 0.5 * magnitude.max() else range(len(labels))
    order = sorted(pool, key=lambda i: -magnitude[i])
    words = [_WORDS[labels[order[0]]]]
    if len(order) > 1 and magnitude[order[1]] > 0.4 * magnitude[order[0]]:
        words.append(_WORDS[labels[order[1]]].removeprefix("tub ").removeprefix("cabinet "))
    return " + ".join(words)


def vertical_bounce(found: list[Mode]) -> Mode:
    """The mode whose largest component is the tub's vertical translation."""
    bounce = [m for m in found if m.label.startswith(_WORDS["tub_z"])]
    if not bounce:
        raise LookupError("no mode dominated by tub_z")
    return bounce[0]


def table(found: list[Mode]) -> list[str]:
    """The lines ``washsim3d modes`` prints (Hz, rpm, damping ratio, label)."""
    lines = [f"{'f [Hz]':>8} {'rpm':>7} {'zeta':>6}  mode"]
    return lines + [
        f"{m.freq_hz:8.3f} {m.freq_hz * 60:7.1f} {m.damping_ratio:6.3f}  {m.label}" for m in found
    ]

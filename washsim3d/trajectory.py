"""The record of a simulated run: named, decimated signals with their units.

The ground floor of the package: it imports nothing of washsim3d, so the simulator, the
metrics, the health checks and the viewers can all read it without importing each other.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    import pandas

SIGNAL_UNITS = {
    "time": "s",
    "reference_rpm": "rpm",
    "drum_speed_rpm": "rpm",
    "drum_angle_rad": "rad",
    "motor_current_a": "A",
    "motor_voltage_v": "V",
    "motor_torque_nm": "N m",
    "tub_displacement_m": "m",
    "tub_rotation_rad": "rad",
    "tub_acceleration_m_s2": "m/s^2",
    "cabinet_position_m": "m",
    "cabinet_yaw_rad": "rad",
    "damper_stroke_m": "m",
    "damper_velocity_m_s": "m/s",
    "damper_force_n": "N",
    "mr_filtered_volts": "V",
    "command_volts": "V",
    "active_force_n": "N",
    "foot_force_n": "N",
    "foot_pos_m": "m",
    "suspension_force_n": "N",
    "body_pos_m": "m",
    "body_quat_wxyz": "1",
    "laundry_pos_m": "m",
    "unbalance_kg_m": "kg m",
    "unbalance_axial_m": "m",
    "bumper_force_n": "N",
    "bumper_impulse_ns": "N s",
    "bumper_deflection_m": "m",
    "wall_clearance_m": "m",
    "tub_peak_amplitude_m": "m",
    "f_ver_peak_n": "N",
    "f_hor_peak_n": "N",
    "floor_friction_peak_n": "N",
    "foot_normal_peak_n": "N",
    "harmonic_basis_sums": "1",
    "harmonic_force_sums_n": "N",
}
"""Every recorded signal and its unit; multi-axis signals have trailing axes (x, y, z),
dampers (names.DAMPERS) or feet (names.FEET). ``suspension_force_n`` is the force of the
springs, dampers and bellows on the cabinet (world frame; -M g at rest); ``foot_pos_m``
(n, 4, 3) the world position of each foot sphere's centre; ``body_pos_m`` and
``body_quat_wxyz`` are the world poses of names.POSE_BODIES; ``laundry_pos_m`` (n, k, 3) the
world positions of the masses the unbalance is measured from: a laundry load's lumps (k of
them), a point load's mass (k = 1); ``unbalance_kg_m`` (n,)
the unbalance m_u about the drum axis measured from the lumps or the point mass, and
``unbalance_axial_m`` (n,) its axial position in the drum frame (towards the door).
Bumpers (n, names.BUMPERS),
each over the interval that ends at the sample: ``bumper_force_n`` the pad's peak force on
the tub, ``bumper_impulse_ns`` its impulse, ``bumper_deflection_m`` its deepest
compression; ``wall_clearance_m`` (n, names.WALLS) the tub's outline to each wall's inner
face (< 0: beyond it); ``tub_peak_amplitude_m`` (n,) the tub's largest hypot(y, z)
displacement at any physics step of the interval that ends at the sample (0 at the first).
The forces into the cabinet at every physics step of the interval (0 at the first):
``f_ver_peak_n`` the largest |F_z(t) - F_z(0)| and ``f_hor_peak_n`` |F_xy| of the suspension
force, ``floor_friction_peak_n`` the largest |sum of the feet's friction forces|,
``foot_normal_peak_n`` (n, 4) each foot's largest normal force;
``harmonic_basis_sums`` (n, 5) the sums of 1, sin, cos, sin^2 and sin cos of the drum angle
and ``harmonic_force_sums_n`` (n, 5, 3) those of f, f sin and f cos for the suspension force
(x, y, z) and the floor friction (x, y), from which a 1x fit over any run of intervals is
exact at the physics step (metrics.harmonic_windows)."""


@dataclass
class Trajectory:
    """Named, decimated signals (numpy arrays, first axis time) with their units.

    >>> import washsim3d as ws
    >>> trajectory = ws.Trajectory.load("runs/walk_nominal/trajectory.npz")   # doctest: +SKIP
    >>> trajectory["time"][-1], trajectory.units["cabinet_position_m"]       # doctest: +SKIP
    >>> trajectory.to_dataframe()["cabinet_position_m[0]"].iloc[-1]          # doctest: +SKIP
    """

    signals: dict[str, np.ndarray]
    units: dict[str, str] = field(default_factory=lambda: dict(SIGNAL_UNITS))

    def to_dataframe(self) -> pandas.DataFrame:
        """A pandas DataFrame: one row a sample, indexed by ``time`` [s]; one column a scalar
        signal, or one a component of an array signal (``foot_force_n[2,1]``: foot 2, y); the
        units by column in ``frame.attrs["units"]``. pandas rather than xarray: a table of
        samples is what users' scripts, CSV and the usual plotting read, and pandas is the
        more common install; the array signals' axes are few and small (at most 5 x 3)."""
        import pandas

        time = np.asarray(self.signals["time"])
        columns: dict[str, np.ndarray] = {}
        units: dict[str, str] = {}
        for name, values in self.signals.items():
            if name == "time":
                continue
            values = np.asarray(values)
            if values.shape[:1] != time.shape:  # not a time series (none is today)
                continue
            unit = self.units.get(name, "")
            if values.ndim == 1:
                columns[name], units[name] = values, unit
                continue
            for index in np.ndindex(*values.shape[1:]):
                column = f"{name}[{','.join(map(str, index))}]"
                columns[column], units[column] = values[(slice(None), *index)], unit
        frame = pandas.DataFrame(columns, index=pandas.Index(time, name="time"))
        frame.attrs["units"] = units
        return frame

    def __getitem__(self, name: str) -> np.ndarray:
        return self.signals[name]

    def save(self, path: str | Path) -> None:
        np.savez_compressed(
            path, **self.signals, **{f"unit__{k}": np.array(v) for k, v in self.units.items()}
        )

    @classmethod
    def load(cls, path: str | Path) -> Trajectory:
        with np.load(path) as data:
            signals = {k: data[k] for k in data.files if not k.startswith("unit__")}
            units = {k.removeprefix("unit__"): str(data[k]) for k in data.files if k.startswith("unit__")}
        return cls(signals=signals, units=units)

"""A Rerun recording (.rrd) of a simulated run: the 3D machine in motion beside its time series.

Everything temporal goes in with one ``send_columns`` call per entity on the ``sim_time``
duration timeline; the geometry is static, read from the compiled MuJoCo model. The 3D
scene is decimated to ``max_rate_hz``, the time series to ``scalar_rate_hz``.

Over 500 lines because it is one concern, the ``.rrd``, in two halves that share its entity
paths and decimation: the static scene and the time series (the live view logs the same rows).
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
import rerun as rr

from washsim3d.analysis import sections, signals, windows
from washsim3d.errors import InputError
from washsim3d.machine import names
from washsim3d.machine.geometry import bumper_layout, quat_multiply, quat_rotate
from washsim3d.machine.params import MachineParams
from washsim3d.trajectory import Trajectory
from washsim3d.viz import blueprint as bp

FORCE_SCALE_M_PER_N = 1e-3
"""Default length of a foot-force arrow per newton (1 mm per N)."""

DOOR_MARK_X_M = 0.4
"""Cabinet-frame x [m] of the second traced floor point, in front of the door (the origin's
trace lies under the cabinet base, out of sight from most viewpoints)."""

TRACE_LIFT_M = 0.001
"""Height of the floor trace above the floor, m (keeps it from fighting with the floor)."""

FLOOR_HALF_SIZE_M = (0.8, 0.8, 0.005)
"""Half extents of the floor slab drawn under the machine, m; its top face is at z = 0."""

_SUSPENSION_STYLE = {
    # path: (element names, colour, radius m); the site pairs come from names.element_sites
    bp.SPRINGS: (names.SPRINGS, (40, 120, 220), 0.006),
    bp.DAMPERS: (names.DAMPERS, (230, 120, 20), 0.010),
    bp.BELLOWS: (names.BELLOWS, (60, 170, 90), 0.004),
}

_REQUIRED = (
    "time",
    "reference_rpm",
    "drum_speed_rpm",
    "tub_displacement_m",
    "cabinet_position_m",
    "cabinet_yaw_rad",
    "damper_force_n",
    "mr_filtered_volts",
    "foot_force_n",
    "foot_pos_m",
    "suspension_force_n",
    "body_pos_m",
    "body_quat_wxyz",
    "wall_clearance_m",
)

_APP_ID_BAD = re.compile(r"[^A-Za-z0-9_.\-]+")


# --- small, tested helpers ----------------------------------------------------------------
def wxyz_to_xyzw(q: np.ndarray) -> np.ndarray:
    """MuJoCo quaternion(s) (..., 4) as (w, x, y, z) to Rerun's (..., 4) as (x, y, z, w)."""
    q = np.asarray(q, dtype=float)
    if q.shape[-1:] != (4,):
        raise InputError("quaternion", q.shape, "an array whose last axis has length 4 (w, x, y, z)")
    return q[..., [1, 2, 3, 0]]


def sanitize_application_id(application_id: str) -> str:
    """A Rerun-safe application id: runs of characters other than ``[A-Za-z0-9_.-]`` (``/``,
    spaces) become ``_``. Rerun 0.41 would otherwise rewrite a ``/`` itself, with a warning."""
    if not isinstance(application_id, str) or not application_id.strip():
        raise InputError(
            "application_id", application_id, "a non-empty string, e.g. 'washsim3d_<experiment>'"
        )
    clean = _APP_ID_BAD.sub("_", application_id.strip()).strip("_")
    if not clean:
        raise InputError("application_id", application_id, "at least one letter, digit, '_', '.' or '-'")
    return clean


def decimation_stride(time: np.ndarray, max_rate_hz: float) -> int:
    """The fixed sample stride that keeps rows at most ``max_rate_hz`` [Hz] apart (from the
    median sample step of ``time`` (n,) [s]; 1 for two samples or fewer)."""
    if not (math.isfinite(max_rate_hz) and max_rate_hz > 0):
        raise InputError("max_rate_hz", max_rate_hz, "a finite rate > 0 Hz")
    if len(time) <= 2:
        return 1
    dt = float(np.median(np.diff(time)))
    if not dt > 0:
        raise InputError("time", dt, "strictly increasing sample times")
    return max(1, math.ceil(1.0 / (max_rate_hz * dt) - 1e-9))


def decimation_indices(
    time: np.ndarray, max_rate_hz: float, *, start: int = 0, final: bool = True
) -> np.ndarray:
    """Sample indices (k,) at a fixed stride (:func:`decimation_stride`) so rows come at most
    ``max_rate_hz`` [Hz] apart; the last sample is always kept when ``final``. ``start``:
    only the indices from there on (the rows a live recording has not sent yet; with
    ``final=False`` while the run goes on, its last sample is kept only if it is on the stride)."""
    n = len(time)
    stride = decimation_stride(time, max_rate_hz)
    idx = np.arange(-(-start // stride) * stride, n, stride)
    if final and n - 1 >= start and (n - 1) % stride:
        idx = np.append(idx, n - 1)
    return idx


def derived_series(trajectory: Trajectory, params: MachineParams) -> dict[str, np.ndarray]:
    """The plotted quantities computed from the trajectory, each (n,), SI units, all by
    :mod:`washsim3d.analysis` (the numbers of summary.json): those of
    :func:`streamed_series` and ``force_ratio``, the same-instant 1x F_hor / F_ver of each
    sample's revolution window (NaN outside one; known only once the window is complete).
    """
    return {**streamed_series(trajectory, params), "force_ratio": windows.force_ratio_series(trajectory)}


def streamed_series(
    trajectory: Trajectory, params: MachineParams, *, start: int = 0, slip: np.ndarray | None = None
) -> dict[str, np.ndarray]:
    """The derived series whose value at a sample needs only the samples up to it, for the
    samples from ``start`` on, each (n - start, ...), SI units (a live recording computes
    them on each new part of the run: with ``slip`` (4,) m, the foot slip at sample
    ``start - 1``, the values equal those of the whole run bit for bit).

    ``f_ver`` [N]: dynamic vertical force on the cabinet, |F_z(t) - F_z(0)| (the static -M g
    is the first sample); ``f_hor`` [N]: |F_xy| of the suspension force; ``f_rsf`` [N]: the
    sliding margin sum_i mu_i N_i - |sum of foot horizontal forces| with each foot's own
    mu_i of ``params`` (> 0: no sliding); ``walk`` [m]: planar distance of the cabinet from
    its start; ``yaw`` [rad]. Per foot (n, 4), order names.FEET: ``foot_normal`` [N] and
    ``foot_slip`` [m] (path while loaded); ``lift_off_class`` 0 all feet on, 1 rocking, 2 hop
    and ``chatter`` 0/1 (signals.lift_off_classes).
    """
    if not isinstance(params, MachineParams):
        raise InputError("params", params, "the run's MachineParams (their floor gives each foot's mu)")
    if start > 0:
        if slip is None:
            raise InputError("slip", slip, "the foot slip (4,) m at sample start - 1 when start > 0")
        # sample 0 (the reference of f_ver and the walk), then the new samples
        recorded = trajectory.signals
        part = Trajectory(signals={k: np.concatenate([v[:1], v[start:]]) for k, v in recorded.items()})
        since = Trajectory(signals={k: v[start - 1 :] for k, v in recorded.items()})
        foot_slip = signals.foot_slip_series(since, initial=slip)[1:]
        rows = slice(1, None)
    else:
        part, foot_slip, rows = trajectory, signals.foot_slip_series(trajectory), slice(None)
    f_ver, f_hor = signals.transmitted_forces(part)
    classes = signals.lift_off_classes(part, params)
    series = {
        "foot_normal": np.asarray(part["foot_force_n"][:, :, 2], dtype=float),
        "lift_off_class": classes["rocking"] + 2.0 * classes["hop"],
        "chatter": classes["chatter"].astype(float),
        "f_ver": f_ver,
        "f_hor": f_hor,
        "f_rsf": signals.sliding_margin(part, params),
        "walk": signals.walk_series(part),
        "yaw": np.asarray(part["cabinet_yaw_rad"], dtype=float),
    }
    return {"foot_slip": foot_slip, **{k: v[rows] for k, v in series.items()}}


# --- model frames -------------------------------------------------------------------------
AT_REST_BODIES = (
    *names.BUMPERS,
    *(names.foot_pad(f) for f in names.FEET),  # the rubber feet: < 1 mm
    *(names.damper_bush(d) for d in names.DAMPERS),  # the damper bushes: F_c / (k/2) = 2 mm
    *(names.damper_sleeve(d) for d in names.DAMPERS),  # inside the damper body: +/- free stroke
)
"""Bodies on joints drawn at their joints' zero: their travel is a few millimetres (the
dampers' sleeves ride inside the damper bodies, where nothing of them is seen)."""


def pose_frame(
    model: mujoco.MjModel,
    body_id: int,
    pos: np.ndarray | None = None,
    quat_wxyz: np.ndarray | None = None,
    *,
    at_rest: tuple[str, ...] = (),
) -> tuple[int | None, np.ndarray, np.ndarray]:
    """A frame (pos (3,) m, quat (4,) w first) given on ``body_id``, re-expressed on the nearest
    ancestor among names.POSE_BODIES; returns (its index in POSE_BODIES or None for the world,
    pos, quat). Bodies passed on the way must be welded (no joints), or be named in
    ``at_rest`` (taken at their joints' zero: the bumper pads, whose travel is millimetres)."""
    p = np.zeros(3) if pos is None else np.asarray(pos, dtype=float)
    q = np.array([1.0, 0.0, 0.0, 0.0]) if quat_wxyz is None else np.asarray(quat_wxyz, dtype=float)
    b = int(body_id)
    while b != 0:
        name = model.body(b).name
        if name in names.POSE_BODIES:
            return names.POSE_BODIES.index(name), p, q
        if model.body_jntnum[b] != 0 and name not in at_rest:
            raise InputError("body", name, f"a body welded to one of {names.POSE_BODIES} (it has joints)")
        p = model.body_pos[b] + quat_rotate(model.body_quat[b], p)
        q = quat_multiply(model.body_quat[b], q)
        b = int(model.body_parentid[b])
    return None, p, q


def site_world_positions(
    model: mujoco.MjModel, body_pos: np.ndarray, body_quat: np.ndarray, sites: Sequence[str]
) -> np.ndarray:
    """World positions (n, len(sites), 3) [m] of model sites from recorded body poses
    (body_pos (n, 4, 3) m, body_quat (n, 4, 4) w first, bodies in names.POSE_BODIES order)."""
    out = np.empty((body_pos.shape[0], len(sites), 3))
    for k, site in enumerate(sites):
        s = model.site(site)
        index, p, _ = pose_frame(
            model,
            int(model.site_bodyid[s.id]),
            model.site_pos[s.id],
            model.site_quat[s.id],
            at_rest=AT_REST_BODIES,
        )
        if index is None:
            out[:, k] = p
        else:
            out[:, k] = body_pos[:, index] + quat_rotate(body_quat[:, index], p)
    return out


# --- the recording ------------------------------------------------------------------------
def _rgba(rgba: np.ndarray) -> np.ndarray:
    return np.clip(np.round(np.asarray(rgba) * 255.0), 0, 255).astype(np.uint8)


def _check_trajectory(trajectory: Trajectory) -> int:
    missing = [k for k in _REQUIRED if k not in trajectory.signals]
    if missing:
        raise InputError("trajectory", missing, "a trajectory with every signal of SIGNAL_UNITS")
    n = len(trajectory["time"])
    nb = len(names.POSE_BODIES)
    if n < 1:
        raise InputError("trajectory", n, "at least one sample")
    if trajectory["body_pos_m"].shape != (n, nb, 3) or trajectory["body_quat_wxyz"].shape != (n, nb, 4):
        raise InputError(
            "body_pos_m/body_quat_wxyz",
            (trajectory["body_pos_m"].shape, trajectory["body_quat_wxyz"].shape),
            f"shapes ({n}, {nb}, 3) and ({n}, {nb}, 4), bodies {names.POSE_BODIES}",
        )
    return n


def _log_geometry(rec: rr.RecordingStream, model: mujoco.MjModel) -> None:
    """Static shapes: each geom under its posed body (or the world), in the body's frame."""
    half = np.asarray(FLOOR_HALF_SIZE_M)
    rec.log(
        bp.FLOOR,
        rr.Boxes3D(half_sizes=[half], centers=[(0.0, 0.0, -half[2])], colors=[(150, 150, 150, 255)]),
        static=True,
        strict=True,
    )
    for g in range(model.ngeom):
        kind = int(model.geom_type[g])
        if kind == mujoco.mjtGeom.mjGEOM_PLANE:
            continue  # the floor slab stands in for planes
        if _laundry_only_in_time(model, g):
            continue
        index, pos, quat = pose_frame(
            model,
            int(model.geom_bodyid[g]),
            model.geom_pos[g],
            model.geom_quat[g],
            at_rest=AT_REST_BODIES,
        )
        parent = bp.WORLD if index is None else bp.body_path(names.POSE_BODIES[index])
        name = model.geom(g).name or f"geom_{g}"
        size = model.geom_size[g]
        color = [_rgba(model.geom_rgba[g])]
        xyzw = [wxyz_to_xyzw(quat)]
        if kind == mujoco.mjtGeom.mjGEOM_BOX:
            shape = rr.Boxes3D(
                half_sizes=[size], centers=[pos], quaternions=xyzw, colors=color, fill_mode="solid"
            )
        elif kind == mujoco.mjtGeom.mjGEOM_SPHERE:
            shape = rr.Ellipsoids3D(radii=[size[0]], centers=[pos], colors=color, fill_mode="solid")
        elif kind == mujoco.mjtGeom.mjGEOM_ELLIPSOID:
            shape = rr.Ellipsoids3D(
                half_sizes=[size], centers=[pos], quaternions=xyzw, colors=color, fill_mode="solid"
            )
        elif kind == mujoco.mjtGeom.mjGEOM_CYLINDER:
            shape = rr.Cylinders3D(
                lengths=[2.0 * size[1]],
                radii=[size[0]],
                centers=[pos],
                quaternions=xyzw,
                colors=color,
                fill_mode="solid",
            )
        elif kind == mujoco.mjtGeom.mjGEOM_CAPSULE:
            start = pos - quat_rotate(quat, np.array([0.0, 0.0, size[1]]))
            shape = rr.Capsules3D(
                lengths=[2.0 * size[1]], radii=[size[0]], translations=[start], quaternions=xyzw, colors=color
            )
        else:
            continue  # meshes and height fields are not drawn
        rec.log(f"{parent}/{name}", shape, static=True, strict=True)


def _laundry_only_in_time(model: mujoco.MjModel, geom: int) -> bool:
    """A laundry geom the static scene leaves out: a lump (drawn in time, bp.LAUNDRY) or one of
    the drum's collision boxes (its wall, back and door: the drum's shell shows the drum)."""
    name = model.geom(geom).name
    body = model.body(int(model.geom_bodyid[geom])).name
    return names.is_lump(body) or name.startswith("drum_wall_") or name in (names.DRUM_BACK, names.DRUM_DOOR)


def _lump_geoms(model: mujoco.MjModel) -> list[int]:
    """The lumps' sphere geoms, in order (none for a point load)."""
    out = []
    while (g := mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, names.lump_geom(len(out)))) >= 0:
        out.append(g)
    return out


def write_recording(
    path: Path,
    trajectory: Trajectory,
    model: mujoco.MjModel,
    *,
    application_id: str,
    params: MachineParams,
    max_rate_hz: float = 30.0,
    scalar_rate_hz: float = 100.0,
    force_scale_m_per_n: float = FORCE_SCALE_M_PER_N,
    supervisor: dict[str, Any] | None = None,
) -> Path:
    """Write the trajectory as a Rerun .rrd file at ``path`` (with the default blueprint); returns it.

    ``params`` are the run's machine (each foot's floor mu for the sliding margin F_rsf); the 3D scene
    is logged at most ``max_rate_hz`` [Hz], the plots at most ``scalar_rate_hz`` [Hz]; foot
    forces are drawn as arrows ``force_scale_m_per_n`` [m/N] long; ``supervisor``: the spin
    supervisor's decision (summary.json's), its attempts put in the event log. A live
    recording (:mod:`viz.live`) logs the same rows with the same functions, part by part.
    """
    _check_trajectory(trajectory)
    app_id = sanitize_application_id(application_id)
    check_force_scale(force_scale_m_per_n)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)

    rec = rr.RecordingStream(app_id)
    rec.save(path, default_blueprint=bp.make_blueprint(params))
    try:
        log_static(rec, model)
        log_samples(
            rec,
            model,
            trajectory,
            params,
            max_rate_hz=max_rate_hz,
            scalar_rate_hz=scalar_rate_hz,
            force_scale=force_scale_m_per_n,
        )
        log_after_run(rec, trajectory, params, scalar_rate_hz=scalar_rate_hz, force_scale=force_scale_m_per_n)
        log_supervisor(rec, supervisor)
    finally:
        rec.flush()
        rec.disconnect()
    return path


def check_force_scale(force_scale_m_per_n: float) -> None:
    if not (math.isfinite(force_scale_m_per_n) and force_scale_m_per_n > 0):
        raise InputError("force_scale_m_per_n", force_scale_m_per_n, "a finite scale > 0 m/N")


def log_static(rec: rr.RecordingStream, model: mujoco.MjModel) -> None:
    """What does not change in time: the axes, the geometry and every temporal entity's style."""
    rec.log(bp.WORLD, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True, strict=True)
    _log_geometry(rec, model)
    lumps = _lump_geoms(model)
    if lumps:  # their radii and colours once; their centres in time (_log_scene)
        rec.log(
            bp.LAUNDRY,
            rr.Ellipsoids3D.from_fields(
                half_sizes=[[model.geom_size[g][0]] * 3 for g in lumps],
                colors=[_rgba(model.geom_rgba[g]) for g in lumps],
                fill_mode="solid",
            ),
            static=True,
            strict=True,
        )
    for path, (elements, color, radius) in _SUSPENSION_STYLE.items():
        rec.log(
            path,
            rr.LineStrips3D.from_fields(
                colors=[color], radii=[radius], labels=list(elements), show_labels=False
            ),
            static=True,
            strict=True,
        )
    rec.log(
        bp.FOOT_FORCES,
        rr.Arrows3D.from_fields(
            colors=[(200, 30, 30)], radii=[0.006], labels=list(names.FEET), show_labels=False
        ),
        static=True,
        strict=True,
    )
    for path, _, color in _TRACES:
        rec.log(path, rr.LineStrips3D.from_fields(colors=[color], radii=[0.004]), static=True, strict=True)
    for group in bp.PLOT_GROUPS:
        width = len(group.series)
        rec.log(
            group.path,
            rr.SeriesLines(names=list(group.series), colors=list(group.colors), widths=[1.5] * width),
            static=True,
            strict=True,
        )


def log_samples(
    rec: rr.RecordingStream,
    model: mujoco.MjModel,
    trajectory: Trajectory,
    params: MachineParams,
    *,
    start: int = 0,
    final: bool = True,
    slip: np.ndarray | None = None,
    max_rate_hz: float = 30.0,
    scalar_rate_hz: float = 100.0,
    force_scale: float = FORCE_SCALE_M_PER_N,
) -> np.ndarray:
    """The temporal rows of the samples from ``start`` on (the whole run's decimation grid,
    :func:`decimation_indices`, its last sample with ``final``): the 3D scene and every plot
    but the force ratio (:func:`streamed_series`; ``slip``: the foot slip at sample
    ``start - 1``). Returns the foot slip (4,) m at the last sample (for the next part)."""
    time = np.asarray(trajectory["time"], dtype=float)
    idx3d = decimation_indices(time, max_rate_hz, start=start, final=final)
    idx_s = decimation_indices(time, scalar_rate_hz, start=start, final=final)
    if len(idx3d):
        stride = decimation_stride(time, max_rate_hz)
        previous = max(0, (int(idx3d[0]) - 1) // stride * stride)  # the row before, for the trace
        _log_scene(rec, model, time, idx3d, previous, trajectory, force_scale)
    derived = streamed_series(trajectory, params, start=start, slip=slip)
    if len(idx_s):
        _log_plots(rec, time[idx_s], plot_values(trajectory, derived, start), idx_s - start)
    return derived["foot_slip"][-1]


def log_after_run(
    rec: rr.RecordingStream,
    trajectory: Trajectory,
    params: MachineParams,
    *,
    scalar_rate_hz: float = 100.0,
    force_scale: float = FORCE_SCALE_M_PER_N,
) -> None:
    """What is known only once the run is over: the per-window force ratio (a window is
    complete only at its end), the strikes and the event log."""
    time = np.asarray(trajectory["time"], dtype=float)
    idx = decimation_indices(time, scalar_rate_hz)
    ratio = {bp.FORCE_RATIO.path: windows.force_ratio_series(trajectory)[:, None]}
    _log_plots(rec, time[idx], ratio, idx)
    _log_strikes(rec, trajectory, params, force_scale)
    _log_events(rec, trajectory, params)


_TRACES = (
    (bp.FLOOR_TRACE_ORIGIN, np.zeros(3), (250, 200, 30)),
    (bp.FLOOR_TRACE_DOOR, np.array([DOOR_MARK_X_M, 0.0, 0.0]), (30, 200, 250)),
)
"""The floor traces: entity, cabinet-frame point [m] traced on the floor, colour."""


def _log_scene(
    rec: rr.RecordingStream,
    model: mujoco.MjModel,
    time: np.ndarray,
    idx: np.ndarray,
    previous: int,
    trajectory: Trajectory,
    force_scale: float,
) -> None:
    """Body transforms, suspension lines, foot-force arrows and the floor trace at the rows
    idx; ``previous``: the row before idx[0] (where the trace's first segment starts)."""
    k = len(idx)
    times = [rr.TimeColumn(bp.TIMELINE, duration=time[idx])]
    rows = np.concatenate([[previous], idx])
    pos = np.asarray(trajectory["body_pos_m"], dtype=float)[rows]
    quat = np.asarray(trajectory["body_quat_wxyz"], dtype=float)[rows]
    before, pos, quat = (pos[0], quat[0]), pos[1:], quat[1:]
    for b, body in enumerate(names.POSE_BODIES):
        rec.send_columns(
            bp.body_path(body),
            indexes=times,
            columns=rr.Transform3D.columns(translation=pos[:, b], quaternion=wxyz_to_xyzw(quat[:, b])),
            strict=True,
        )

    for path, (elements, _, _) in _SUSPENSION_STYLE.items():
        pairs = [names.element_sites(e) for e in elements]
        sites = [s for pair in pairs for s in pair]
        ends = site_world_positions(model, pos, quat, sites).reshape(k * len(pairs), 2, 3)
        rec.send_columns(
            path,
            indexes=times,
            columns=rr.LineStrips3D.columns(strips=ends.astype(np.float32)).partition([len(pairs)] * k),
            strict=True,
        )

    if _lump_geoms(model):  # the laundry's lumps, each a free body of the world
        lumps = np.asarray(trajectory["laundry_pos_m"], dtype=float)
        rec.send_columns(
            bp.LAUNDRY,
            indexes=times,
            columns=rr.Ellipsoids3D.columns(centers=lumps[idx].reshape(-1, 3).astype(np.float32)).partition(
                [lumps.shape[1]] * k
            ),
            strict=True,
        )

    feet = [model.geom(f) for f in names.FEET]
    radius = np.array([model.geom_size[foot.id][0] for foot in feet])
    contacts = np.asarray(trajectory["foot_pos_m"], dtype=float)[idx].copy()
    contacts[:, :, 2] -= radius  # the arrow starts where the sphere touches the floor
    vectors = np.asarray(trajectory["foot_force_n"], dtype=float)[idx] * force_scale
    rec.send_columns(
        bp.FOOT_FORCES,
        indexes=times,
        columns=rr.Arrows3D.columns(
            origins=contacts.reshape(-1, 3).astype(np.float32),
            vectors=vectors.reshape(-1, 3).astype(np.float32),
        ).partition([len(feet)] * k),
        strict=True,
    )

    # Floor traces: one segment per row (previous to current point); the blueprint shows every
    # row up to the time cursor, so the path grows with time at a cost linear in its length.
    c = names.POSE_BODIES.index(names.CABINET)
    cabinet = np.concatenate([before[0][c][None], pos[:, c]])
    cabinet_quat = np.concatenate([before[1][c][None], quat[:, c]])
    for path, point, _ in _TRACES:
        trace = cabinet + quat_rotate(cabinet_quat, point)
        trace[:, 2] = TRACE_LIFT_M
        segments = np.stack([trace[:-1], trace[1:]], axis=1).astype(np.float32)
        rec.send_columns(path, indexes=times, columns=rr.LineStrips3D.columns(strips=segments), strict=True)


def plot_values(
    trajectory: Trajectory, derived: dict[str, np.ndarray], start: int = 0
) -> dict[str, np.ndarray]:
    """Each plot's values (entity path -> (n - start, series)) in its unit, from the samples
    from ``start`` on and their derived series (:func:`streamed_series`, the same samples)."""

    def signal(name: str) -> np.ndarray:
        return np.asarray(trajectory[name])[start:]

    values = {
        bp.TUB_DISPLACEMENT.path: signal("tub_displacement_m") * 1e3,
        bp.DRUM_SPEED.path: np.column_stack([signal("drum_speed_rpm"), signal("reference_rpm")]),
        bp.DAMPER_FORCE.path: signal("damper_force_n"),
        bp.MR_VOLTS.path: signal("mr_filtered_volts"),
        bp.TRANSMITTED_FORCE.path: np.column_stack([derived["f_ver"], derived["f_hor"]]),
        bp.SLIDING_MARGIN.path: derived["f_rsf"][:, None],
        bp.WALK_DISTANCE.path: derived["walk"][:, None] * 1e3,
        bp.WALK_YAW.path: np.degrees(derived["yaw"])[:, None],
        bp.CLEARANCE.path: signal("wall_clearance_m") * 1e3,
        bp.FOOT_NORMAL.path: derived["foot_normal"],
        bp.FOOT_SLIP.path: derived["foot_slip"] * 1e3,
        bp.LIFT_OFF.path: np.column_stack([derived["lift_off_class"], derived["chatter"]]),
    }
    if "unbalance_kg_m" in trajectory.signals:  # (a trajectory saved before issue 24 lacks it)
        values[bp.UNBALANCE.path] = signal("unbalance_kg_m")[:, None]
        values[bp.UNBALANCE_AXIAL.path] = signal("unbalance_axial_m")[:, None] * 1e3
    return values


def _log_plots(
    rec: rr.RecordingStream, times: np.ndarray, values: dict[str, np.ndarray], rows: np.ndarray
) -> None:
    """One Scalars column per plot group in ``values`` (several series per row) at ``rows``
    of its values, on the sim_time ``times`` (s, one per row)."""
    index = [rr.TimeColumn(bp.TIMELINE, duration=times)]
    for group in bp.PLOT_GROUPS:
        if group.path not in values:
            continue
        data = np.asarray(values[group.path], dtype=float)[rows]
        width = len(group.series)
        if data.shape != (len(rows), width):
            raise InputError(group.path, data.shape, f"({len(rows)}, {width}) values")
        rec.send_columns(
            group.path,
            indexes=index,
            columns=rr.Scalars.columns(scalars=data.reshape(-1)).partition([width] * len(rows)),
            strict=True,
        )


def _log_strikes(
    rec: rr.RecordingStream, trajectory: Trajectory, params: MachineParams, force_scale: float
) -> None:
    """Each strike (sections.strikes) as an event: an arrow at its pad, the wall's push on the
    tub (``force_scale`` m/N), shown from its peak sample to its end, and a text line."""
    found = sections.strikes(trajectory, params)
    rec.log(bp.STRIKES, rr.Arrows3D.from_fields(colors=[(250, 60, 200)], radii=[0.008]), static=True)
    if not found:
        return
    layout = bumper_layout(params)
    time = np.asarray(trajectory["time"], dtype=float)
    tub = names.POSE_BODIES.index(names.TUB)
    radius = params.bumpers.radius
    for strike in found:
        k = int(np.searchsorted(time, strike["time_s"]))
        spot = layout[strike["bumper"]]
        pos, quat = trajectory["body_pos_m"][k, tub], trajectory["body_quat_wxyz"][k, tub]
        tip = pos + quat_rotate(quat, spot["centre"] + radius * spot["normal"])
        push = -quat_rotate(quat, spot["normal"]) * strike["peak_force_n"] * force_scale
        rec.set_time(bp.TIMELINE, duration=strike["time_s"])
        rec.log(
            bp.STRIKES,
            rr.Arrows3D(origins=[tip], vectors=[push], labels=[f"{strike['peak_force_n']:.0f} N"]),
        )
        rec.log(
            bp.STRIKE_LOG,
            rr.TextLog(
                f"t = {strike['time_s']:.2f} s: {strike['wall']} ({strike['bumper']}), "
                f"program {strike['program_rpm']:.0f} rpm, drum {strike['speed_rpm']:.0f} rpm, "
                f"{strike['peak_force_n']:.0f} N, {strike['impulse_ns']:.2f} N s, "
                f"pad {strike['deflection_m'] * 1e3:.1f} mm",
                level=rr.TextLogLevel.WARN,
            ),
        )
        rec.set_time(bp.TIMELINE, duration=strike["time_s"] + max(strike["duration_s"], 0.05))
        rec.log(bp.STRIKES, rr.Clear(recursive=False))


def log_supervisor(rec: rr.RecordingStream, decision: dict[str, Any] | None) -> None:
    """Each of the spin supervisor's estimates (and what it did on it) as a line of the event
    log at its time; nothing for a run without a supervisor."""
    for attempt in (decision or {}).get("attempts", []):
        action = {
            "redistribute": "redistribute",
            "refuse": "spin refused",
            "spin": f"spin at {decision['spin_rpm']:.0f} rpm",
        }[attempt["action"]]
        rec.set_time(bp.TIMELINE, duration=attempt["time_s"])
        rec.log(
            bp.EVENT_LOG,
            rr.TextLog(
                f"t = {attempt['time_s']:.2f} s: supervisor: ripple {attempt['ripple_std_rpm']:.2f} rpm, "
                f"unbalance {attempt['estimated_unbalance_kg_m']:.3f} kg m, cap "
                f"{attempt['spin_cap_rpm']:.0f} rpm: {action}",
                level=rr.TextLogLevel.INFO if attempt["action"] == "spin" else rr.TextLogLevel.WARN,
            ),
        )


def _log_events(rec: rr.RecordingStream, trajectory: Trajectory, params: MachineParams) -> None:
    """Each event onset (sections.events) as a text line on the timeline."""
    for event in sections.events(trajectory, params):
        rec.set_time(bp.TIMELINE, duration=event["time_s"])
        rec.log(
            bp.EVENT_LOG,
            rr.TextLog(
                f"t = {event['time_s']:.2f} s: {event['event']}, program {event['program_rpm']:.0f} rpm, "
                f"drum {event['speed_rpm']:.0f} rpm",
                level=rr.TextLogLevel.INFO,
            ),
        )

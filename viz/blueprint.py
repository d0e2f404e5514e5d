"""The Rerun layout of a washsim3d recording: entity paths, plot groups and the blueprint (as code).

The 3D scene lives under ``world/`` (one entity per posed body, its geoms as children),
the time series under ``plots/`` (one entity per plot, one series per scalar instance).
"""

from __future__ import annotations

from dataclasses import dataclass

import rerun as rr
import rerun.blueprint as rrb

from washsim3d.machine.params import MachineParams

TIMELINE = "sim_time"
"""The duration timeline every temporal row is logged on (seconds of simulated time)."""

WORLD = "world"
FLOOR = "world/floor"
SUSPENSION = "world/suspension"
SPRINGS = f"{SUSPENSION}/springs"
DAMPERS = f"{SUSPENSION}/dampers"
BELLOWS = f"{SUSPENSION}/bellows"
FOOT_FORCES = "world/foot_forces"
LAUNDRY = "world/laundry"
"""The laundry's lumps (load.model = "laundry"): spheres at their world positions."""
FLOOR_TRACE = "world/floor_trace"
FLOOR_TRACE_ORIGIN = f"{FLOOR_TRACE}/origin"
FLOOR_TRACE_DOOR = f"{FLOOR_TRACE}/door"
STRIKES = "world/strikes"
"""An arrow at the pad of each strike, the wall's force on the tub, while the strike lasts."""
STRIKE_LOG = "log/strikes"
"""One text line per strike (time, wall, speeds, force, impulse)."""
EVENT_LOG = "log/events"
"""One text line per event onset: first slide, yaw and translational slip, the first
rocking, hop and chatter sample (metrics), each with its program and drum speed."""


def body_path(body: str) -> str:
    """Entity path of a posed body (its transform is the body's world pose)."""
    return f"{WORLD}/{body}"


@dataclass(frozen=True)
class PlotGroup:
    """One time-series plot: its entity, title, unit and the names/colours of its series."""

    path: str
    title: str
    unit: str
    series: tuple[str, ...]
    colors: tuple[tuple[int, int, int], ...]


_RGB = ((214, 39, 40), (44, 160, 44), (31, 119, 180))
_PAIR = ((31, 119, 180), (255, 127, 14))

TUB_DISPLACEMENT = PlotGroup("plots/tub_displacement", "Tub displacement", "mm", ("x", "y", "z"), _RGB)
DRUM_SPEED = PlotGroup(
    "plots/drum_speed", "Drum and program speed", "rpm", ("drum", "program"), ((31, 119, 180), (255, 127, 14))
)
DAMPER_FORCE = PlotGroup("plots/damper_force", "Damper force", "N", ("left", "right"), _PAIR)
MR_VOLTS = PlotGroup("plots/mr_volts", "MR filtered voltage", "V", ("left", "right"), _PAIR)
TRANSMITTED_FORCE = PlotGroup(
    "plots/transmitted_force", "Transmitted force", "N", ("F_ver (dynamic)", "F_hor"), _PAIR
)
SLIDING_MARGIN = PlotGroup(
    "plots/sliding_margin", "Sliding margin F_rsf", "N", ("F_rsf",), ((148, 103, 189),)
)
WALK_DISTANCE = PlotGroup("plots/walk/distance", "Walk distance", "mm", ("distance",), ((140, 86, 75),))
WALK_YAW = PlotGroup("plots/walk/yaw", "Cabinet yaw", "deg", ("yaw",), ((227, 119, 194),))
_FEET = ((214, 39, 40), (44, 160, 44), (31, 119, 180), (255, 127, 14))
FOOT_NORMAL = PlotGroup(
    "plots/feet/normal_force", "Foot normal force", "N",
    ("front_left", "front_right", "rear_left", "rear_right"), _FEET,
)  # fmt: skip
FOOT_SLIP = PlotGroup(
    "plots/feet/slip", "Foot slip (path while loaded)", "mm",
    ("front_left", "front_right", "rear_left", "rear_right"), _FEET,
)  # fmt: skip
LIFT_OFF = PlotGroup(
    "plots/feet/lift_off", "Lift-off: 1 rocking, 2 hop; chatter", "1", ("class", "chatter"), _PAIR
)
FORCE_RATIO = PlotGroup(
    "plots/force_ratio", "F_hor / F_ver at 1x, per revolution", "1", ("ratio",),
    ((23, 190, 207),),
)  # fmt: skip
CLEARANCE = PlotGroup(
    "plots/clearance",
    "Tub clearance to the walls",
    "mm",
    ("back", "front", "left", "right", "top", "base"),
    ((214, 39, 40), (44, 160, 44), (31, 119, 180), (255, 127, 14), (148, 103, 189), (140, 86, 75)),
)

UNBALANCE = PlotGroup("plots/load/unbalance", "Unbalance m_u (measured)", "kg m", ("m_u",), ((214, 39, 40),))
UNBALANCE_AXIAL = PlotGroup(
    "plots/load/unbalance_axial", "Unbalance axial position (+: door)", "mm", ("x",), ((31, 119, 180),)
)

PLOT_GROUPS = (
    TUB_DISPLACEMENT,
    DRUM_SPEED,
    DAMPER_FORCE,
    MR_VOLTS,
    TRANSMITTED_FORCE,
    SLIDING_MARGIN,
    WALK_DISTANCE,
    WALK_YAW,
    CLEARANCE,
    FOOT_NORMAL,
    FOOT_SLIP,
    LIFT_OFF,
    FORCE_RATIO,
    UNBALANCE,
    UNBALANCE_AXIAL,
)
"""Every plot, in layout order (two columns, read down then across)."""


def _trace_overrides() -> list[rrb.VisibleTimeRanges | rrb.Visualizer]:
    """A trace entity shows all its rows from the start up to the time cursor (it grows)."""
    return [
        rrb.VisibleTimeRanges(
            timeline=TIMELINE,
            start=rr.TimeRangeBoundary.infinite(),
            end=rr.TimeRangeBoundary.cursor_relative(),
        ),
        rr.LineStrips3D.from_fields().visualizer(),
    ]


TABS = (
    ("Walk", (WALK_DISTANCE, WALK_YAW, DRUM_SPEED)),
    ("Tub", (TUB_DISPLACEMENT, CLEARANCE, DAMPER_FORCE, MR_VOLTS)),
    ("Forces", (TRANSMITTED_FORCE, SLIDING_MARGIN, FORCE_RATIO)),
    ("Feet", (FOOT_NORMAL, FOOT_SLIP, LIFT_OFF)),
    ("Load", (UNBALANCE, UNBALANCE_AXIAL, DRUM_SPEED)),
)
"""The plots by topic, one tab each (the first, the walk, open): three a tab (four with MR
dampers), so that each reads at 1600 x 1000 (its legend whole, ticks on its axes)."""


def shown(group: PlotGroup, params: MachineParams | None) -> bool:
    """Whether a machine has the element a plot shows (no MR voltage without MR dampers)."""
    return not (group is MR_VOLTS and params is not None and params.suspension.damper_kind != "mr")


def _plot(group: PlotGroup) -> rrb.TimeSeriesView:
    whole_run = rrb.VisibleTimeRange(
        TIMELINE, start=rrb.TimeRangeBoundary.infinite(), end=rrb.TimeRangeBoundary.infinite()
    )
    # the whole run is queried and shown, whatever the cursor (not a window around it)
    everything = rrb.TimeRange(start=rrb.TimeRangeBoundary.infinite(), end=rrb.TimeRangeBoundary.infinite())
    return rrb.TimeSeriesView(
        origin=group.path,
        name=f"{group.title} [{group.unit}]",
        plot_legend=rrb.PlotLegend(corner="LeftTop", visible=True),
        time_ranges=whole_run,
        axis_x=rrb.TimeAxis(view_range=everything),
    )


def make_blueprint(params: MachineParams | None = None) -> rrb.Blueprint:
    """The default layout: the 3D machine and the logs on the left, the plots in tabs by topic
    on the right (:data:`TABS`; the plots of elements ``params`` lacks left out), the time
    cursor following the data, so that a finished recording opens at its end (the walk it
    made in view)."""
    scene = rrb.Spatial3DView(
        origin=WORLD,
        contents=f"{WORLD}/**",
        name="Machine",
        line_grid=rrb.LineGrid3D(visible=True, spacing=0.1),
        eye_controls=rrb.EyeControls3D(
            kind=rrb.Eye3DKind.Orbital,
            position=(1.35, -1.05, 0.95),
            look_target=(0.0, 0.0, 0.4),
            eye_up=(0.0, 0.0, 1.0),
        ),
        overrides={path: _trace_overrides() for path in (FLOOR_TRACE_ORIGIN, FLOOR_TRACE_DOOR)},
    )
    tabs = [rrb.Vertical(*(_plot(g) for g in groups if shown(g, params)), name=name) for name, groups in TABS]
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(
                scene,
                rrb.Tabs(  # full width: a log line is long
                    rrb.TextLogView(origin=EVENT_LOG, name="Events"),
                    rrb.TextLogView(origin=STRIKE_LOG, name="Strikes"),
                ),
                row_shares=(3.0, 1.0),
            ),
            rrb.Tabs(*tabs, active_tab=0),
            column_shares=(1.1, 1.0),
        ),
        rrb.TimePanel(timeline=TIMELINE, state="collapsed", play_state="following"),
        collapse_panels=True,
    )

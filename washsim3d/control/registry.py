"""The controller kinds: the one list from which every other list of kinds derives.

:data:`KINDS` maps a kind's name (the ``kind`` of a scenario's ``[controller]`` table) to
its :class:`Kind`: the class, the compiled law's code, the gains a scenario may set (with
their ranges, from which washsim3d.inputs.scenario_schema builds the table's pydantic section),
whether it takes a control period and its default. Active kinds apply a force on the tub;
the others never inject energy, and all of those but ``passive`` command the MR damper.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

from washsim3d.control import active
from washsim3d.control import controllers as ctl
from washsim3d.control.supervision import SpinSupervisor
from washsim3d.errors import InputError
from washsim3d.machine.dampers import VOLTAGE_RANGE
from washsim3d.machine.drive import MAX_SPEED_RPM

ACTIVE_DT: float = active.AccelerationFeedback.ctrl_dt
"""s: the control period (and the physics step) of an active controller: the filtered
acceleration loop needs dt < 2 tau / (1 + K/M) = 0.105 ms (K = 170, M = 61 kg, tau = 0.2 ms)."""


@dataclass(frozen=True)
class Range:
    """The values a gain may take in a scenario file (None: no bound).

    ``items``: the gain is a list of at least one such value; ``default``: the value a
    table without the key gets (None: the controller class's own default applies).
    """

    ge: float | None = None
    gt: float | None = None
    le: float | None = None
    lt: float | None = None
    unit: str = ""
    items: bool = False
    default: float | None = None


VOLTS = Range(ge=VOLTAGE_RANGE[0], le=VOLTAGE_RANGE[1], unit="V")
"""An MR damper command voltage (washsim3d.machine.dampers.VOLTAGE_RANGE)."""


@dataclass(frozen=True)
class Kind:
    """One controller kind.

    ``law``: the code of its compiled law (``controllers.LAW_*``), None where it only exists
    in Python; ``gains``: the gains a scenario may set, in table order; ``ctrl_dt``: whether
    it takes a control period ``ctrl_dt_s``; ``default_ctrl_dt`` (s): the period when none is
    given (None: every physics step).
    """

    name: str
    cls: type[ctl.Controller]
    law: int | None
    gains: dict[str, Range] = field(default_factory=dict)
    ctrl_dt: bool = True
    default_ctrl_dt: float | None = None
    supervises: bool = False  # it also rewrites the program at sample times (washsim3d.sim.supervisor)

    @property
    def semi_active(self) -> bool:
        """It never injects energy (the class's ``semi_active``)."""
        return self.cls.semi_active

    @property
    def active(self) -> bool:
        """It applies an active force on the tub."""
        return not self.semi_active

    @property
    def passive(self) -> bool:
        """No controller at all (a supervisor with a passive damper law is one)."""
        return self.law == ctl.LAW_PASSIVE and not self.supervises

    @property
    def constant_voltage(self) -> bool:
        """An open-loop MR damper at a fixed voltage (the simulation's ``volts``)."""
        return self.law == ctl.LAW_CONSTANT

    @property
    def needs_mr(self) -> bool:
        """It commands the MR damper voltage (semi-active, not passive)."""
        return self.semi_active and self.law != ctl.LAW_PASSIVE


def _kinds(*kinds: Kind) -> dict[str, Kind]:
    return {k.name: k for k in kinds}


_ACTIVE_GAINS = {
    "gain": Range(ge=0.0, unit="kg"),
    "tau": Range(gt=0.0, unit="s"),
    # the schedule over drum speed and the actuators' limit (active.AF_WINDOW, REPETITIVE_WINDOW)
    "speed_on_rpm": Range(ge=0.0, le=MAX_SPEED_RPM, unit="rpm"),
    "speed_off_rpm": Range(gt=0.0, le=MAX_SPEED_RPM, unit="rpm"),
    "fade_rpm": Range(gt=0.0, le=MAX_SPEED_RPM, unit="rpm"),
    "force_limit_n": Range(gt=0.0, le=10_000.0, unit="N"),
}
KINDS: dict[str, Kind] = _kinds(
    Kind("passive", ctl.Passive, ctl.LAW_PASSIVE, ctrl_dt=False),
    Kind(
        "mr_constant",
        ctl.ConstantVoltage,
        ctl.LAW_CONSTANT,
        {"volts": replace(VOLTS, default=0.0)},
        ctrl_dt=False,
    ),
    Kind(
        "mr_scheduled",
        ctl.ScheduledMR,
        ctl.LAW_SCHEDULED,
        {
            "speeds_rpm": Range(ge=0.0, le=MAX_SPEED_RPM, unit="rpm", items=True),
            "volts": replace(VOLTS, items=True),
        },
    ),
    Kind("skyhook_on_off", ctl.SkyhookOnOff, ctl.LAW_SKYHOOK_ON_OFF, {"v_high": VOLTS, "v_low": VOLTS}),
    Kind(
        "skyhook_continuous",
        ctl.SkyhookContinuous,
        ctl.LAW_SKYHOOK_CONTINUOUS,
        {"c_sky": Range(ge=0.0, unit="N s/m"), "newton_per_volt": Range(gt=0.0, unit="N/V")},
    ),
    Kind("groundhook", ctl.Groundhook, ctl.LAW_GROUNDHOOK, {"v_high": VOLTS}),
    Kind(
        "sky_ground_hybrid",
        ctl.SkyGroundHybrid,
        ctl.LAW_SKY_GROUND_HYBRID,
        {
            "alpha": Range(ge=0.0, le=1.0),
            "c_sky": Range(ge=0.0, unit="N s/m"),
            "c_ground": Range(ge=0.0, unit="N s/m"),
            "newton_per_volt": Range(gt=0.0, unit="N/V"),
        },
    ),
    Kind("lyapunov", ctl.Lyapunov, ctl.LAW_LYAPUNOV),
    Kind("bang_bang", ctl.DecentralizedBangBang, ctl.LAW_BANG_BANG, {"g_factor": Range(ge=0.0)}),
    Kind(
        "clipped_optimal",
        ctl.ClippedOptimal,
        ctl.LAW_CLIPPED_OPTIMAL,
        {"q_x": Range(ge=0.0), "q_v": Range(ge=0.0), "r": Range(gt=0.0)},
    ),
    Kind(
        "acceleration_feedback",
        active.AccelerationFeedback,
        ctl.LAW_ACCELERATION_FEEDBACK,
        _ACTIVE_GAINS,
        default_ctrl_dt=ACTIVE_DT,
    ),
    Kind(
        "repetitive",
        active.Repetitive,
        ctl.LAW_REPETITIVE,  # its delay line in the law's constants array
        {**_ACTIVE_GAINS, "q_tau": Range(gt=0.0, unit="s")},
        default_ctrl_dt=ACTIVE_DT,
    ),
    Kind(
        "spin_supervisor",
        SpinSupervisor,
        ctl.LAW_PASSIVE,  # the damper law; the supervision rewrites the program (sim.supervisor)
        {
            "plateau_rpm": Range(gt=0.0, le=MAX_SPEED_RPM, unit="rpm"),
            "distribution_rpm": Range(gt=0.0, le=MAX_SPEED_RPM, unit="rpm"),
            "ramp_rpm_per_s": Range(ge=0.0, unit="rpm/s"),
            "settle_s": Range(ge=0.0, unit="s"),
            "measure_s": Range(gt=0.0, unit="s"),
            "cut_plateau": Range(ge=0.0, le=1.0),
            "brake": Range(ge=0.0, le=1.0),
            "calibration_std_rpm": Range(ge=0.0, unit="rpm", items=True),
            "calibration_unbalance_kg_m": Range(ge=0.0, unit="kg m", items=True),
            "unbalance_kg_m": Range(ge=0.0, unit="kg m", items=True),
            "spin_rpm": Range(ge=0.0, le=MAX_SPEED_RPM, unit="rpm", items=True),
        },
        ctrl_dt=False,
        supervises=True,
    ),
)
"""Every controller kind, in the order the CLI and the comparison list them."""

CONTROLLERS: tuple[str, ...] = tuple(KINDS)
ACTIVE: tuple[str, ...] = tuple(name for name, kind in KINDS.items() if kind.active)
"""The kinds that apply an active force (the rest never inject energy)."""


def kind_of(name: object) -> Kind:
    """The :class:`Kind` named ``name``; else InputError naming the kinds."""
    kind = KINDS.get(name) if isinstance(name, str) else None
    if kind is None:
        raise InputError("controller", name, "one of " + ", ".join(KINDS))
    return kind

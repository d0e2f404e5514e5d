"""Machine parameters: frozen dataclasses in SI units, each field with its unit and source.

The MJCF (``mjcf/washer``) holds the topology; these dataclasses hold the values, applied
through ``mujoco.MjSpec`` by :mod:`washsim3d.machine.model`. Parameter sets are named after their
source, in :mod:`washsim3d.machine.parameter_sets`; the value type (unit, source, range)
is :mod:`washsim3d.quantities`.

Over 500 lines because it is one concern, the fields: one dataclass per component, each
field with its unit, source and range (``SuspensionParams`` also carries the reduction of
its layout to the vertical SDOF values, the algebra that ties its fields together).

Frames: x along the drum axis towards the door, y lateral, z up. "Tub frame" positions
are relative to the tub's body origin (the tub axis centre); "cabinet frame" positions
are relative to the cabinet's origin on the floor under its centre.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

from washsim3d.quantities import Checked, quantity

_THESIS = "thesis (ITU 2002)"
_OURS = "washsim3d choice, see mjcf/washer/README.md"
_TURKAY = "Tuerkay et al. 1995 MSSP 9(4)"


@dataclass(frozen=True, kw_only=True)
class SdofParams(Checked):
    """The thesis's single-degree-of-freedom model, eq. 2.2, with its walk quantities."""

    mass: float = quantity(61.0, unit="kg", source=_THESIS + " Table 2.1", gt=0)
    stiffness: float = quantity(16000.0, unit="N/m", source=_THESIS + " Table 2.1", gt=0)
    damping: float = quantity(515.0, unit="N s/m", source=_THESIS + " Table 2.1", ge=0)
    unbalance: float = quantity(0.7, unit="kg m", source=_THESIS + " Table 2.1", ge=0)
    machine_mass: float = quantity(77.0, unit="kg", source=_THESIS + " eq. 2.11", gt=0)
    friction: float = quantity(0.4, unit="1", source=_THESIS + " section 2.5", ge=0)
    horizontal_ratio: float = quantity(0.25, unit="1", source=_THESIS + " eq. 2.13 (F_hor = F_ver / 4)", ge=0)
    gravity: float = quantity(9.81, unit="m/s^2", source=_THESIS + " eq. 2.11", gt=0)
    damper_friction: float = quantity(
        0.0,
        unit="N",
        source=_THESIS + " eq. 2.1 (total vertical Coulomb level F_C; 0: the viscous equivalent of eq. 2.2)",
        ge=0,
    )
    damper_free_stroke: float = quantity(
        0.0,
        unit="m",
        source="vertical free stroke s of the friction (SuspensionParams.damper_free_stroke / |d_z|;"
        " 0: none)",
        ge=0,
    )

    @property
    def natural_frequency(self) -> float:
        """Undamped natural frequency omega_n = sqrt(k/M) in rad/s."""
        return math.sqrt(self.stiffness / self.mass)

    @property
    def damping_ratio(self) -> float:
        """zeta = c / (2 sqrt(k M)) (Table 2.1)."""
        return self.damping / (2.0 * math.sqrt(self.stiffness * self.mass))

    @property
    def peak_amplitude(self) -> float:
        """Largest steady amplitude of eq. 2.5 over speed, m: with F_0 = m_u omega^2 the peak
        is at r = 1 / sqrt(1 - 2 zeta^2), X = (m_u / M) / (2 zeta sqrt(1 - zeta^2))
        (zeta < 1/sqrt 2; above, the amplitude rises to m_u / M at infinite speed)."""
        zeta = self.damping_ratio
        if zeta**2 >= 0.5:
            return self.unbalance / self.mass
        return (self.unbalance / self.mass) / (2.0 * zeta * math.sqrt(1.0 - zeta**2))


FOOT_KINDS = ("contact", "rubber")


@dataclass(frozen=True, kw_only=True)
class CabinetParams(Checked):
    """The free cabinet on four feet (``foot_kind``): the foot_* fields below foot_kind are
    the rubber feet's (each foot a pad body on a vertical slide joint with a spring and a
    damper, over a stiff contact)."""

    mass: float = quantity(16.0, unit="kg", source="77 kg machine (eq. 2.11) - 61 kg suspended", gt=0)
    depth: float = quantity(0.60, unit="m", source=_OURS + " (x, typical 60 cm)", gt=0)
    width: float = quantity(0.60, unit="m", source=_OURS + " (y, typical 60 cm)", gt=0)
    height: float = quantity(0.85, unit="m", source=_OURS + " (typical 85 cm)", gt=0)
    foot_radius: float = quantity(
        0.02, unit="m", source=_OURS + " (sphere feet slide closest to Coulomb)", gt=0
    )
    foot_inset: float = quantity(0.04, unit="m", source=_OURS, ge=0)
    foot_height_offsets: tuple[float, ...] = quantity(
        (0.0, 0.0, 0.0, 0.0),
        unit="m",
        source="a machine that is not level: each foot's height change (order names.FEET)",
        ge=-0.01,
        le=0.01,
        length=(4,),
    )
    foot_timeconst: float = quantity(
        0.005,
        unit="s",
        source=_OURS + " (contact feet: contact solref time constant, >= 2 sim steps)",
        gt=0,
    )
    foot_kind: str = quantity(
        "contact",
        unit="",
        source="contact: today's soft-contact spheres on the cabinet; rubber: a pad on a vertical"
        " spring and damper over a stiff contact (issue 14; mjcf/washer/README.md, Feet)",
        choices=FOOT_KINDS,
    )
    foot_contact_timeconst: float = quantity(
        0.001,
        unit="s",
        source=_OURS + " (rubber feet: pad-floor contact solref, >= 2 sim steps; stiff against the pad)",
        gt=0,
    )
    foot_stiffness: float = quantity(
        5.0e5,
        unit="N/m",
        source=_OURS
        + " (per foot, floor to cabinet: a Shore A 50-60 rubber cap 30-40 mm across, 5-8 mm thick,"
        " 0.5-5e6 N/m, in series with the cabinet's foot mount; mjcf/washer/README.md)",
        gt=0,
    )
    foot_loss_factor: float = quantity(
        0.15, unit="1", source=_OURS + " (NR/SBR/EPDM compounds 0.05-0.3; mjcf/washer/README.md)", ge=0
    )
    foot_loss_freq_hz: float = quantity(
        60.0,
        unit="Hz",
        source=_OURS
        + " (where the viscous foot damper c = eta k / omega has the rubber's loss: the cabinet's"
        " bounce on its feet, 57 Hz at the nominal stiffness)",
        gt=0,
    )
    foot_pad_mass: float = quantity(
        0.15,
        unit="kg",
        source=_OURS
        + " (the body under each foot spring, taken from the cabinet: a real foot with its levelling"
        " screw is 0.05-0.1 kg; the damper needs dt c / m <= 1.1 at the 0.5 ms step)",
        gt=0,
    )
    foot_contact_impedance: float = quantity(
        0.9,
        unit="1",
        source=_OURS + " (rubber feet: solimp d, MuJoCo's default d0; 0.95 chattered while sliding)",
        gt=0,
        lt=1,
    )

    foot_contact_dampratio: float = quantity(
        0.5,
        unit="1",
        source=_OURS
        + " (solref damping ratio of the pad-floor contact: its stiffness goes as 1 / ratio^2 at the"
        " same damping, so the contact's own loss in series with the rubber stays small)",
        gt=0,
        le=1,
    )

    @property
    def foot_damping(self) -> float:
        """The foot's damper c = eta k / omega (omega = 2 pi foot_loss_freq_hz) on a rigid floor
        contact: the viscous damper that dissipates the rubber's loss per cycle at that
        frequency, N s/m (the joint's own, feet.foot_joint_damping, allows for the contact)."""
        return self.foot_loss_factor * self.foot_stiffness / (2.0 * math.pi * self.foot_loss_freq_hz)


@dataclass(frozen=True, kw_only=True)
class FloorParams(Checked):
    """Floor friction at the feet (thesis: wet 0.3, dry 0.5, nominal 0.4)."""

    friction: float = quantity(0.4, unit="1", source=_THESIS + " eqs. 2.11-2.12", ge=0, le=5)
    friction_per_foot: tuple[float, ...] = quantity(
        (),
        unit="1",
        source="per-foot mu (order names.FEET); empty: every foot has `friction`",
        ge=0,
        le=5,
        length=(0, 4),
    )

    def foot_friction(self, index: int) -> float:
        return self.friction_per_foot[index] if self.friction_per_foot else self.friction


@dataclass(frozen=True, kw_only=True)
class TubParams(Checked):
    """Tub shell with counterweights; the tub frame is the tub axis centre."""

    shell_mass: float = quantity(24.0, unit="kg", source=_OURS + " (M = 61 kg split)", gt=0)
    counterweight_front_mass: float = quantity(8.0, unit="kg", source=_OURS + " (concrete, front)", ge=0)
    counterweight_top_mass: float = quantity(10.0, unit="kg", source=_OURS + " (concrete, top)", ge=0)
    radius: float = quantity(0.26, unit="m", source=_OURS, gt=0)
    rear_x: float = quantity(-0.25, unit="m", source=_OURS + " (tub frame)", lt=0)
    front_x: float = quantity(0.22, unit="m", source=_OURS + " (tub frame)", gt=0)
    center_x: float = quantity(-0.03, unit="m", source=_OURS + " (cabinet frame)")
    center_z: float = quantity(0.50, unit="m", source=_OURS + " (cabinet frame)", gt=0)
    counterweight_top_half_size: tuple[float, ...] = quantity(
        (0.12, 0.06, 0.03),
        unit="m",
        source=_OURS + " (half sizes x, y, z of the top block)",
        gt=0,
        length=(3,),
    )
    counterweight_top_z: float = quantity(
        0.29,
        unit="m",
        source=_OURS + " (tub frame, centre of the top block; its top is 20 mm below the top panel)",
    )


@dataclass(frozen=True, kw_only=True)
class DrumParams(Checked):
    """Drum (with the motor rotor and shaft) on a hinge along the tub axis.

    J_dsm and the bearing/air damping B = B0 + B1 m_balanced are a least-squares fit of the
    thesis's coast-down time constants 3.2, 5.3, 7.6, 10.5 s at 0, 3, 6, 9 kg (section
    3.3.2, eq. 3.27) with this laundry shell (``washsim3d.machine.drive.fit_coast_down``).
    """

    mass: float = quantity(11.0, unit="kg", source=_OURS + " (M = 61 kg split)", gt=0)
    axial_inertia: float = quantity(0.22594, unit="kg m^2", source="coast-down fit (J_dsm, eq. 3.24)", gt=0)
    transverse_inertia: float = quantity(0.45, unit="kg m^2", source=_OURS + " (shell estimate)", gt=0)
    bearing_damping: float = quantity(0.070321, unit="N m s/rad", source="coast-down fit (B0)", ge=0)
    bearing_damping_per_kg: float = quantity(
        -0.0017059, unit="N m s/(rad kg)", source="coast-down fit (B1: losses fall slightly with load)"
    )
    radius: float = quantity(0.24, unit="m", source=_OURS, gt=0)
    half_length: float = quantity(0.19, unit="m", source=_OURS, gt=0)
    servo_gain: float = quantity(
        1.0e4, unit="N m s/rad", source=_OURS + " (speed hold: ripple < 1e-4 relative)", ge=0
    )
    lifter_count: int = quantity(
        3,
        unit="1",
        source="lifters (paddles) on the drum's inner wall, evenly spaced: production drums have three"
        " (issue 24); built only with load.model = 'laundry'",
        ge=0,
        le=12,
    )
    lifter_height: float = quantity(
        0.04,
        unit="m",
        source=_OURS + " (radial height of each lifter; production lifters stand 3-6 cm off the wall)",
        gt=0,
        le=0.12,
    )


UNBALANCE_POSITIONS = ("front", "middle", "rear")
LOAD_MODELS = ("point", "laundry")
DAMPER_KINDS = ("viscous", "friction", "mr", "bingham")
MR_SETS = ("washer_mr", "spencer_1997")
SPRING_MOUNTS = ("top", "bottom")


@dataclass(frozen=True, kw_only=True)
class LoadParams(Checked):
    """Laundry, one of two models (``model``).

    ``"point"``: a balanced shell on the drum wall and a point unbalance glued to it at every
    speed (the SDOF comparisons and every result before issue 24). ``"laundry"``: the wet
    load (``laundry_dry_mass`` with ``water_content``) as ``lump_count`` soft spheres free in
    the drum, which has lifters (DrumParams.lifter_*): they tumble below Froude 1 and stay on
    the wall above it, and the unbalance is measured from them (Washer.unbalance); the
    balanced shell and the point mass are then not built (the ``balanced_mass`` and
    ``unbalance_*`` fields are unused). docs/topics/laundry.md.
    """

    model: str = quantity(
        "point",
        unit="",
        source="point: a balanced shell and a point unbalance; laundry: lumps in a drum with lifters"
        " (issue 24; docs/topics/laundry.md)",
        choices=LOAD_MODELS,
    )

    balanced_mass: float = quantity(4.5, unit="kg", source=_OURS + " (M = 61 kg split)", ge=0)
    laundry_radius: float = quantity(0.22, unit="m", source=_OURS, gt=0)
    unbalance_mass: float = quantity(3.5, unit="kg", source=_THESIS + " Table 2.1 (0.7 kg m at 0.2 m)", ge=0)
    unbalance_radius: float = quantity(0.20, unit="m", source=_THESIS + " Table 2.1", ge=0)
    unbalance_position: str = quantity("middle", unit="", source=_OURS, choices=UNBALANCE_POSITIONS)
    unbalance_axial_offset: float = quantity(
        0.12, unit="m", source=_OURS + " (front/rear distance from drum centre)", ge=0
    )
    rated_unbalance: float = quantity(
        0.7,
        unit="kg m",
        source=_THESIS + " Table 2.1 / ch. 5: 'the maximum unbalanced mass of 3.5 kg ... radius of"
        " 0.2 m' (the design load of washsim3d check; the load above is what the run spins)",
        ge=0,
    )

    laundry_dry_mass: float = quantity(
        3.5,
        unit="kg",
        source=_OURS + " (dry load; a 7 kg front loader's half load, household loads 1-8 kg dry)",
        gt=0,
        le=12,
    )
    water_content: float = quantity(
        1.0,
        unit="kg/kg",
        source="water held per kg of dry cloth: about 1.5-2.5 soaked, 0.5-1 after a drain and"
        " distribution, 0.4-0.7 after a 1000-1400 rpm spin (cotton; " + _OURS + ")",
        ge=0,
        le=4,
    )
    lump_count: int = quantity(
        12,
        unit="1",
        source=_OURS + " (a load's garments bunch into a handful to a few dozen lumps)",
        ge=1,
        le=64,
    )
    lump_radius: float = quantity(
        0.05,
        unit="m",
        source=_OURS + " (a bunched towel or shirt, wet: 0.5 kg in a 5 cm sphere is a bulk density of"
        " 950 kg/m^3; plausible 0.03-0.08 m)",
        gt=0.005,
        le=0.12,
    )
    cloth_drum_friction: float = quantity(
        0.5,
        unit="1",
        source=_OURS + " (wet cotton on perforated stainless steel and on the lifters; plausible 0.3-0.7)",
        ge=0,
        le=2,
    )
    cloth_cloth_friction: float = quantity(
        0.7,
        unit="1",
        source=_OURS + " (wet cotton on cotton; plausible 0.5-1.0)",
        ge=0,
        le=2,
    )
    lump_rolling_friction: float = quantity(
        0.04,
        unit="m",
        source=_OURS + " (a wet lump flattens on the wall and does not roll: its rolling resistance"
        " arm, MuJoCo's rolling friction, is about the half-width of its flattened contact; a sphere"
        " with less rolls between the lifters at any speed, since rolling needs no sliding friction;"
        " holding a lump of radius R still on the wall needs R / sqrt(Fr^2 - 1), 0.032 m at 100 rpm;"
        " plausible 0.02-0.06 m; docs/topics/laundry.md)",
        ge=0,
        le=0.2,
    )
    lump_timeconst: float = quantity(
        0.002,
        unit="s",
        source=_OURS + " (contact solref time constant of a lump: on the wall it gives 3 mm at 600 rpm,"
        " 7.5 mm at 1000 rpm (measured, docs/topics/laundry.md), a wet cloth cake's squeeze;"
        " >= 2 physics steps, MuJoCo's stability rule)",
        gt=0,
        le=0.1,
    )
    lump_dampratio: float = quantity(
        1.0,
        unit="1",
        source=_OURS + " (contact solref damping ratio: wet cloth hardly bounces, critically damped)",
        gt=0,
        le=5,
    )
    lump_hold_froude: float = quantity(
        4.0,
        unit="1",
        source="Froude number w^2 r / g at a lump's radius above which it may be held to the drum"
        " (issue 24 item 3: Fr >> 1, 137 rpm at 0.19 m; 0: never held; docs/topics/laundry.md)",
        ge=0,
        le=1000,
    )
    lump_hold_after_s: float = quantity(
        1.0,
        unit="s",
        source=_OURS + " (how long a lump must have stayed put on the drum at >= lump_hold_froude"
        " before it is held: the load has settled on the wall)",
        gt=0,
        le=60,
    )
    lump_seed: int = quantity(
        0,
        unit="1",
        source="the seed of the lumps' starting places (a heap on the drum's floor, jittered)",
        ge=0,
        le=2**31 - 1,
    )

    @property
    def laundry(self) -> bool:
        """Whether the load is lumps (``model = "laundry"``)."""
        return self.model == "laundry"

    @property
    def wet_mass(self) -> float:
        """The laundry model's wet load: dry mass x (1 + water content), kg."""
        return self.laundry_dry_mass * (1.0 + self.water_content)

    @property
    def lump_mass(self) -> float:
        """Mass of one lump, kg (the wet load shared equally)."""
        return self.wet_mass / self.lump_count

    @property
    def carried_mass(self) -> float:
        """The load the drum carries, kg: balanced + unbalance (point), the wet load (laundry)."""
        return self.wet_mass if self.laundry else self.balanced_mass + self.unbalance_mass

    @property
    def bearing_mass(self) -> float:
        """The laundry mass in the bearing-damping fit B = B0 + B1 m (DrumParams), kg: the
        balanced shell's (point), the wet load's (laundry)."""
        return self.wet_mass if self.laundry else self.balanced_mass

    def without_unbalance(self) -> LoadParams:
        """The baseline's load (same program, no unbalance): the point mass removed; a laundry
        load becomes a balanced shell of its wet mass (the same mass, spread evenly)."""
        if self.laundry:
            return dataclasses.replace(self, model="point", balanced_mass=self.wet_mass, unbalance_mass=0.0)
        return dataclasses.replace(self, unbalance_mass=0.0)

    @property
    def unbalance_moment(self) -> float:
        """m_u of the thesis: unbalance mass times radius, kg m."""
        return self.unbalance_mass * self.unbalance_radius

    @property
    def unbalance_x(self) -> float:
        """Axial position of the unbalance in the drum frame, m."""
        sign = {"front": 1.0, "middle": 0.0, "rear": -1.0}[self.unbalance_position]
        return sign * self.unbalance_axial_offset


@dataclass(frozen=True, kw_only=True)
class SuspensionParams(Checked):
    """Four top springs, two bottom dampers and the front gasket (bellows).

    Springs hang vertically from the cabinet top; dampers lean by ``damper_angle`` from
    vertical in the transverse plane (negative: inwards, a V under the tub) and by
    ``damper_fore_aft_angle`` fore and aft (each base away from the other damper), the
    left one at ``damper_left_x``, the right one at ``damper_right_x`` (diagonal: one
    ahead of the suspended centre of mass, one behind it). The gasket is eight tendons
    around the door ring, each leaning ``bellows_angle`` forward: four radial ones (top,
    bottom, left, right) and four tangential ones at the 45 deg points (alternately
    clockwise and anticlockwise, so they add torsion about the drum axis without coupling
    it to translation), each with a linear + cubic stiffness, a viscous damping and a
    Coulomb ``bellows_friction`` (rubber hysteresis).
    With ``spring_mount = "bottom"`` the four springs are struts from the cabinet base to the
    tub's underside instead (``spring_friction``: friction struts; ``strut_mount_stiffness``:
    their base mounts' angular stiffness); ``side_damper_*`` adds a lateral damper
    (Tuerkay et al. 1995; every default leaves them out).
    """

    spring_stiffness: float = quantity(3625.0, unit="N/m", source="thesis_2002 reduction", gt=0)
    spring_front_x: float = quantity(0.12, unit="m", source=_OURS + " (tub frame)")
    spring_rear_x: float = quantity(-0.12, unit="m", source=_OURS + " (tub frame)")
    spring_y: float = quantity(0.15, unit="m", source=_OURS + " (tub frame, +/-)", gt=0)
    spring_length: float = quantity(0.13, unit="m", source=_OURS + " (at equilibrium)", gt=0)
    spring_angle: float = quantity(
        0.0,
        unit="rad",
        source=_OURS
        + " (lean of each hanging spring from vertical in the transverse plane, > 0: top ends outwards,"
        " a V seen from the front; 0: vertical, the thesis machine)",
        ge=0,
        lt=1.2,
    )
    damper_kind: str = quantity(
        "viscous",
        unit="",
        source="viscous (thesis eq. 2.2), friction (eq. 2.1), mr (Spencer 1997), bingham (eq. 4.3)",
        choices=DAMPER_KINDS,
    )
    damper_damping: float = quantity(
        343.33, unit="N s/m", source="thesis_2002 reduction (viscous part of every kind but mr)", ge=0
    )
    damper_friction: float = quantity(
        0.0, unit="N", source="Coulomb level F_C of eq. 2.1 per damper (Tuerkay et al. 1995: 44 N)", ge=0
    )
    damper_mr_set: str = quantity("washer_mr", unit="", source="washsim3d.machine.dampers", choices=MR_SETS)
    damper_angle: float = quantity(
        math.radians(-25.0),
        unit="rad",
        source=_OURS + " (from vertical, > 0 leans outwards; -25 deg: a V that damps sway and roll)",
        gt=-1.5,
        lt=1.5,
    )
    damper_fore_aft_angle: float = quantity(
        0.0,
        unit="rad",
        source=_OURS + " (fore-aft lean from vertical; > 0: each base away from the other damper)",
        gt=-1.0,
        lt=1.0,
    )
    damper_left_x: float = quantity(
        0.145,
        unit="m",
        source=_OURS + " (tub frame, left damper's tub anchor: 0.12 m ahead of the suspended centre of mass)",
    )
    damper_right_x: float = quantity(
        -0.095,
        unit="m",
        source=_OURS + " (tub frame, right damper's tub anchor: 0.12 m behind the suspended centre of mass)",
    )
    damper_y: float = quantity(0.13, unit="m", source=_OURS + " (tub frame, +/-)", gt=0)
    damper_length: float = quantity(0.26, unit="m", source=_OURS, gt=0)
    damper_bush_stiffness: float = quantity(
        0.0,
        unit="N/m",
        source=_OURS
        + " (axial stiffness of the rubber bush at EACH end of a damper; the two act in series, k/2;"
        " plausible 5e4-5e5 N/m for a damper eye bush, no source gives it; 0: rigid mounts, none built)",
        ge=0,
    )
    damper_bush_loss_factor: float = quantity(
        0.15,
        unit="1",
        source=_OURS + " (rubber loss factor eta, NR/SBR/EPDM compounds 0.05-0.3, as the feet's)",
        ge=0,
        le=1,
    )
    damper_bush_loss_freq_hz: float = quantity(
        2.0,
        unit="Hz",
        source=_OURS
        + " (where the bush's viscous damper c = eta k / omega has the rubber's loss: the suspension modes)",
        gt=0,
    )
    damper_bush_mass: float = quantity(
        0.3,
        unit="kg",
        source=_OURS
        + " (the damper's body between its bushes, taken from the cabinet's mass: a washer friction"
        " damper weighs 0.3-0.6 kg; MuJoCo's soft friction constraint is scaled by this mass)",
        gt=0,
    )
    damper_free_stroke: float = quantity(
        0.0,
        unit="m",
        source=_OURS
        + " (free stroke s of a friction damper: a lost motion of +/-s in series with its friction, so"
        " the friction acts only on the part of a stroke beyond 2 s after each reversal (energy"
        " 4 F (X - s) per cycle at amplitude X > s, none below); free-stroke friction dampers are a"
        " product class for washers, no source in REFERENCES.md gives a number: plausible 2-10 mm;"
        " 0: none built; friction dampers only, other damper kinds ignore it)",
        ge=0,
        le=0.03,
    )
    bellows_stiffness: float = quantity(
        500.0, unit="N/m", source=_OURS + " (per radial element; 8 elements: radial 1500 N/m in all)", ge=0
    )
    bellows_tangential_stiffness: float = quantity(
        500.0,
        unit="N/m",
        source=_OURS + " (per tangential element: torsion about the drum axis 4 k r^2 cos^2 a)",
        ge=0,
    )
    bellows_damping: float = quantity(
        20.0,
        unit="N s/m",
        source=_OURS + " (per element, all 8; loss factor c omega / k = 0.29 at the 1.17 Hz rocking mode)",
        ge=0,
    )
    bellows_friction: float = quantity(
        0.0,
        unit="N",
        source=_OURS + " (Coulomb level per element, all 8: rubber hysteresis, loss factor 4F/(pi k X))",
        ge=0,
    )
    bellows_progression_length: float = quantity(
        0.12,
        unit="m",
        source=_OURS + " (k3 = k_b / d^2: tangent stiffness +8 % at 20 mm, x4 at d; static sag within 1 %)",
        gt=0,
    )
    bellows_ring_radius: float = quantity(0.15, unit="m", source=_OURS + " (door opening)", gt=0)
    bellows_length: float = quantity(0.15, unit="m", source=_OURS, gt=0)
    bellows_angle: float = quantity(math.radians(30.0), unit="rad", source=_OURS, ge=0, lt=1.5)
    # Bottom struts, friction springs, strut mounts and the side damper (Tuerkay et al. 1995);
    # every default leaves the thesis machine as it is (no element is built for it).
    spring_mount: str = quantity(
        "top",
        unit="",
        source="top: springs hang from the cabinet top (thesis_2002); bottom: struts from the cabinet base "
        + f"to the tub's underside, in compression ({_TURKAY})",
        choices=SPRING_MOUNTS,
    )
    spring_friction: float = quantity(
        0.0,
        unit="N",
        source=f"Coulomb friction of each spring element, a friction strut ({_TURKAY}: 44 N)",
        ge=0,
    )
    strut_mount_stiffness: float = quantity(
        0.0,
        unit="N m/rad",
        source="angular stiffness of each spring's cabinet mount about x and y, a horizontal spring "
        + f"k / L^2 at its tub end ({_TURKAY}: 81 N m/rad); 0: pinned, none built",
        ge=0,
    )
    strut_mount_spring_length: float = quantity(
        0.2,
        unit="m",
        source=_OURS + " (length of the horizontal springs that stand for the mounts; unloaded)",
        gt=0,
    )
    side_damper_friction: float = quantity(
        0.0,
        unit="N",
        source=f"Coulomb friction of the lateral damper on the tub's right ({_TURKAY}: 99 N)",
        ge=0,
    )
    side_damper_damping: float = quantity(
        0.0, unit="N s/m", source="viscous part of the side damper; with zero friction: none built", ge=0
    )
    side_damper_x: float = quantity(0.0, unit="m", source=_OURS + " (tub frame)")
    side_damper_z: float = quantity(
        -0.2,
        unit="m",
        source=_OURS + " (tub frame: on the tub's lower right, horizontal to the right wall)",
    )

    @property
    def side_damper_built(self) -> bool:
        """Whether the model has the side damper (a law that does something)."""
        return self.side_damper_friction > 0 or self.side_damper_damping > 0

    @property
    def strut_mount_lateral_stiffness(self) -> float:
        """Horizontal stiffness of one strut from its mount, k_theta / L^2 in x and in y, N/m.

        A strut of length L pinned to the tub and held at the cabinet by a rotational
        spring k_theta: its end moving u across it turns it by u / L, against k_theta u / L,
        a force k_theta u / L^2 at the tub (linear, small angles).
        """
        return self.strut_mount_stiffness / self.spring_length**2

    @property
    def bushes_built(self) -> bool:
        """Whether each damper's mounts are rubber bushes (a compliant joint in series)."""
        return self.damper_bush_stiffness > 0

    @property
    def free_stroke_built(self) -> bool:
        """Whether each damper has a free stroke (a limited slide joint in series): friction
        dampers only; another damper kind (an MR law a design switches to) has none."""
        return self.damper_free_stroke > 0 and self.damper_kind == "friction"

    @property
    def vertical_free_stroke(self) -> float:
        """The dampers' free stroke seen by a vertical tub motion, m: s / |d_z| (a damper
        leaning from vertical strokes x |d_z| for a vertical x)."""
        return self.damper_free_stroke / self.damper_vertical_cosine

    @property
    def bush_series_stiffness(self) -> float:
        """The two end bushes of one damper in series, N/m: k/2 (identical Kelvin-Voigt bushes
        have one time constant, so their series is exactly k/2 with c/2)."""
        return self.damper_bush_stiffness / 2.0

    @property
    def bush_series_damping(self) -> float:
        """The series bushes' viscous damper c = eta (k/2) / omega at damper_bush_loss_freq_hz, N s/m."""
        omega = 2.0 * math.pi * self.damper_bush_loss_freq_hz
        return self.damper_bush_loss_factor * self.bush_series_stiffness / omega

    def spring_geometric_vertical_stiffness(self, weight: float) -> float:
        """The leaning springs' geometric (tension) share of the vertical stiffness, N/m.

        A spring of tension T and length L along the unit axis d has the stiffness
        k d d^T + (T / L)(I - d d^T); vertically k cos^2 a + (T / L) sin^2 a. The four carry
        the suspended weight W (N) between them, sum T cos a = W, so the tension share is
        W sin^2 a / (L cos a) whatever the front/rear split (0 for hanging vertical springs;
        the struts below the tub are vertical)."""
        a = self.spring_angle
        return weight * math.sin(a) ** 2 / (self.spring_length * math.cos(a))

    @property
    def damper_vertical_cosine(self) -> float:
        """|d_z| of each damper's unit axis: cos(theta) cos(psi), 1."""
        return math.cos(self.damper_angle) * math.cos(self.damper_fore_aft_angle)

    @property
    def bellows_vertical_share(self) -> float:
        """Sum of d_z^2 over the gasket elements per unit element stiffness, split as
        (radial, tangential): top/bottom radial 2 cos^2 a; the four tangential at 45 deg
        4 x 1/2 cos^2 a. Both 2 cos^2 a."""
        return 2.0 * math.cos(self.bellows_angle) ** 2

    @property
    def bellows_vertical_stiffness(self) -> float:
        """The gasket's linear vertical stiffness at equilibrium (unloaded), N/m."""
        return self.bellows_vertical_share * (self.bellows_stiffness + self.bellows_tangential_stiffness)

    @property
    def bellows_vertical_damping(self) -> float:
        """The gasket's linear vertical damping (8 elements of bellows_damping), N s/m."""
        return 2.0 * self.bellows_vertical_share * self.bellows_damping

    @property
    def vertical_stiffness(self) -> float:
        """Linear vertical stiffness at equilibrium: 4 k_s cos^2 a + the gasket's, N/m (a: the
        springs' lean; their tension share is :meth:`spring_geometric_vertical_stiffness`).

        The springs' rate along their axis counts cos^2 a vertically (the tension share of
        leaning springs is :meth:`spring_geometric_vertical_stiffness`), the strut-mount
        springs and the side damper are horizontal, and the gasket is unloaded at
        equilibrium, so this is exact for small vertical motion.
        """
        springs = 4.0 * self.spring_stiffness * math.cos(self.spring_angle) ** 2
        return springs + self.bellows_vertical_stiffness

    @property
    def vertical_damping(self) -> float:
        """Linear vertical damping 2 c cos^2(theta) cos^2(psi) + the gasket's, N s/m."""
        return 2.0 * self.damper_damping * self.damper_vertical_cosine**2 + self.bellows_vertical_damping

    @property
    def vertical_friction(self) -> float:
        """Vertical Coulomb level of the suspension for a vertical tub motion, N: the sum of
        F_i |d_iz| over every friction element (the dampers' only with damper_kind
        "friction"): 2 F_c cos(theta) cos(psi) + F_g cos(a) (2 + 2 sqrt 2) + 4 F_s (the
        springs' own friction, vertical struts; the side damper is horizontal). Its describing-
        function equivalent at amplitude X and frequency omega is c = 4 F / (pi omega X)."""
        friction = self.damper_friction if self.damper_kind == "friction" else 0.0
        dampers = 2.0 * friction * self.damper_vertical_cosine
        gasket = self.bellows_friction * math.cos(self.bellows_angle) * (2.0 + 2.0 * math.sqrt(2.0))
        springs = 4.0 * self.spring_friction  # vertical friction struts (turkay_1995)
        return dampers + gasket + springs


@dataclass(frozen=True, kw_only=True)
class BumperParams(Checked):
    """Rubber bumpers on the tub that stop it at the cabinet (fidelity review R2).

    Each bumper is a sphere pad on a body welded to the tub, meeting the wall it faces in a
    Kelvin-Voigt contact (washsim3d.machine.bumpers): a spring of ``stiffness`` (N/m, the
    pad's force-deflection law) and a damper set from ``restitution`` (damping ratio
    zeta = -ln e / sqrt(pi^2 + ln^2 e), e = exp(-pi zeta / sqrt(1 - zeta^2))), the mass of
    its rig being the suspended mass M shared by the n bumpers facing that wall: the tub
    launched squarely at a wall is stopped by all n at once. Compressed to its
    ``thickness`` the pad is solid: a stiff stop behind it takes over. The pads' masses,
    centres and inertia are taken from the tub body's, so M, the centre of mass and the
    inertia are those of the tub without bumpers.
    """

    radius: float = quantity(0.015, unit="m", source=_OURS + " (sphere pad)", gt=0)
    thickness: float = quantity(
        0.005,
        unit="m",
        source=_OURS + " (how far the pad stands proud of the tub's outline: free clearance = gap - this)",
        ge=0,
    )
    stiffness: float = quantity(
        2.0e5, unit="N/m", source=_OURS + " (rubber pad, 1 kN at 5 mm: it goes solid at its thickness)", gt=0
    )
    restitution: float = quantity(0.7, unit="1", source=_OURS + " (rubber buffer, e 0.6-0.8)", gt=0, lt=1)
    pad_mass: float = quantity(
        0.1,
        unit="kg",
        source=_OURS + " (the rubber pad, part of the tub's mass: 25 pads are 2.5 kg of the 42 kg tub)",
        gt=0,
    )
    friction: float = quantity(
        0.3, unit="1", source="fidelity review R2 (rubber on painted steel, wet)", ge=0
    )
    contact_impedance: float = quantity(
        0.95,
        unit="1",
        source=_OURS + " (solimp d of the solid stops' contacts, MuJoCo's default)",
        gt=0,
        lt=1,
    )

    @property
    def damping_ratio(self) -> float:
        """zeta of the pad on its rig mass, from e = exp(-pi zeta / sqrt(1 - zeta^2))."""
        log_e = math.log(self.restitution)
        return -log_e / math.sqrt(math.pi**2 + log_e**2)

    def damping(self, rig_mass: float) -> float:
        """Joint damping c = 2 zeta sqrt(k m) of a pad that stops ``rig_mass`` (kg), N s/m."""
        return 2.0 * self.damping_ratio * math.sqrt(self.stiffness * rig_mass)


INTEGRATORS = ("implicitfast", "implicit", "RK4", "Euler")


@dataclass(frozen=True, kw_only=True)
class PhysicsParams(Checked):
    """MuJoCo options (contact settings: REFERENCES.md, mujoco issue #3328)."""

    timestep: float = quantity(
        0.0005, unit="s", source=_OURS + " (see docs/topics/physics-step.md)", gt=0, le=0.01, floor=1e-6
    )
    integrator: str = quantity("implicitfast", unit="", source=_OURS, choices=INTEGRATORS)
    impratio: float = quantity(10.0, unit="1", source="REFERENCES.md (creep 0.42 -> 0.02 mm/s)", ge=1)
    noslip_iterations: int = quantity(
        4, unit="1", source="REFERENCES.md (removes residual creep)", ge=0, le=1000
    )
    friction_timeconst: float = quantity(
        0.002,
        unit="s",
        source=_OURS
        + " (dry-friction dampers: 4 % of the Coulomb energy lost at MuJoCo's 0.02 s, 0.1 % here)",
        gt=0,
    )
    gravity: float = quantity(9.81, unit="m/s^2", source=_THESIS + " eq. 2.11", ge=0)


@dataclass(frozen=True, kw_only=True)
class MachineParams:
    """Every value of the 3D machine."""

    name: str = "custom"
    cabinet: CabinetParams = field(default_factory=CabinetParams)
    floor: FloorParams = field(default_factory=FloorParams)
    tub: TubParams = field(default_factory=TubParams)
    drum: DrumParams = field(default_factory=DrumParams)
    load: LoadParams = field(default_factory=LoadParams)
    suspension: SuspensionParams = field(default_factory=SuspensionParams)
    bumpers: BumperParams = field(default_factory=BumperParams)
    physics: PhysicsParams = field(default_factory=PhysicsParams)

    @property
    def suspended_mass(self) -> float:
        """M: tub, counterweights, drum and all laundry, kg."""
        return (
            self.tub.shell_mass
            + self.tub.counterweight_front_mass
            + self.tub.counterweight_top_mass
            + self.drum.mass
            + self.load.carried_mass
        )

    @property
    def machine_mass(self) -> float:
        """Whole machine: cabinet plus suspended mass, kg."""
        return self.cabinet.mass + self.suspended_mass

    @property
    def laundry_half_length(self) -> float:
        """The balanced laundry's shell (radius load.laundry_radius) spans 90 % of the drum's
        length: half of its axial length, m (the model's geom and the drive's inertia)."""
        return 0.9 * self.drum.half_length

    @property
    def vertical_stiffness(self) -> float:
        """k_eq: the suspension's linear vertical stiffness with the leaning springs' tension
        share under the suspended weight, N/m."""
        weight = self.suspended_mass * self.physics.gravity
        s = self.suspension
        return s.vertical_stiffness + s.spring_geometric_vertical_stiffness(weight)

    def to_sdof(self, *, unbalance: float | None = None) -> SdofParams:
        """The SDOF reduction of this parameter set (thesis eq. 2.2): M, k_eq, c_eq, m_u.

        ``unbalance`` (kg m): m_u measured on a run (a laundry load's, Washer.unbalance);
        None: the point unbalance's (0 for a laundry load, whose unbalance is an outcome)."""
        if unbalance is None:
            unbalance = 0.0 if self.load.laundry else self.load.unbalance_moment
        return SdofParams(
            mass=self.suspended_mass,
            stiffness=self.vertical_stiffness,
            damping=self.suspension.vertical_damping,
            unbalance=unbalance,
            machine_mass=self.machine_mass,
            friction=self.floor.friction,
            gravity=self.physics.gravity if self.physics.gravity > 0 else 9.81,
            damper_friction=self.suspension.vertical_friction,
            # the gasket's few newtons of hysteresis are lumped with the dampers' friction and
            # given their free stroke (2 % of the designed machine's F_C)
            damper_free_stroke=self.suspension.vertical_free_stroke
            if self.suspension.free_stroke_built
            else 0.0,
        )


def quantity_meta(path: str) -> dict[str, Any]:
    """The :func:`quantity` metadata (unit, source, range) of machine parameter ``path``
    (dotted, e.g. ``floor.friction``): the one source of its allowed values."""
    obj: Any = MachineParams()
    parts = path.split(".")
    for part in parts[:-1]:
        obj = getattr(obj, part)
    names = {f.name: f for f in dataclasses.fields(obj)}
    return dict(names[parts[-1]].metadata)

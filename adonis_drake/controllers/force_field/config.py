"""Configuration of the force-field controller: the field law, the sequencer, its rate, the servos."""

# No `from __future__ import annotations`: Drake's typed YAML loader reads the real field types.
import dataclasses
import math
from dataclasses import dataclass, field

from adonis_drake.controllers.force_field.law import COMBINATIONS, BellLaw
from adonis_drake.controllers.reflex import reflex_period_s
from adonis_drake.controllers.servos import JOINT_TYPES, PdGains, joint_type
from adonis_drake.model import REPO_ROOT
from adonis_drake.tasks import TaskError
from adonis_drake.tasks.yaml_loading import check_numbers

# The hand-placed control points (the default until the derived ones below keep every pair clear:
# see README, "A believable body").
DEFAULT_CONTROL_POINTS_PATH = REPO_ROOT / "tasks" / "macarena_force_field.yaml"
# The joint released in orientation mode: the forearm's rotation (pronation and supination), which
# turns the palm over. The wrist's flexion and deviation and the humeral rotation stay servoed to
# the plan: released too, the shortest turn pushed the wrist into its limits (README).
RELEASED_JOINT_TYPES = ("wrist_pronation",)
REACH_TIMES = ("config", "dance")
EP_MOTIONS = ("points", "trajectory")
EP_PACES = ("plan", "palm")


def force_field_servo_gains() -> PdGains:
    """Strong servos on waist, neck and wrists; shoulders and elbows get light damping only."""
    base = PdGains()
    kp = dict(base.type_kp)
    kd = dict(base.type_kd)
    for name in JOINT_TYPES:
        if name == "shoulder_rotation":
            # The humeral rotation is servoed to a per-subtask set-point, like the wrists: left
            # free, the hand force leaves the elbow's swivel about the shoulder-hand line
            # unconstrained and the arm rolls into the body (measured: forearm 19 cm inside the
            # torso in subtasks 9-12). Softer than the joint-torque servo.
            kp[name], kd[name] = 40.0, 1.5
        elif name.startswith(("shoulder", "elbow")):
            kp[name] = 0.0
            # N m s/rad: light damping of the arm's null-space (elbow swivel) motion, which the
            # hand force does not reach; a tenth of the joint-torque servos' kd.
            kd[name] = 0.1 * base.type_kd[name]
    return PdGains(type_kp=kp, type_kd=kd)


@dataclass
class ForceFieldConfig:
    """Configuration of the force-field controller (SI units)."""

    # A control-point file; "": control points and arm servo set-points derived from the key postures
    # (the same plan the joint-torque controller tracks).
    control_points_path: str = str(DEFAULT_CONTROL_POINTS_PATH)
    # With control_points_path "": "" plans the key postures by IK from the dance; a path: a
    # key-posture file that overrides them.
    postures_path: str = ""
    field_gain_N_s_m: float = 40.0  # c: about 15-40x the arm's apparent mass at the hand per second
    reach_time_s: float = 1.0  # T: nominal duration of a basis' reach
    # "config": every basis reaches in reach_time_s; "dance": a subtask's bases share its duration
    # (each duration_s / its number of points), so the dance's (or the scenario's timing's) subtask
    # times set the field's pace.
    reach_times: str = "config"
    # "points": each subtask's EPs move through its control points (the paper's field); "trajectory":
    # its palm and elbow EPs follow the plan's path in time, at the minimum-jerk pace the joint-torque
    # controller tracks, with tracking fields (an equilibrium-point trajectory, Flash 1987; Bizzi et
    # al. 1984); needs the plan's postures (the IK plan or a posture file), not a control-point file.
    ep_motion: str = "points"
    # ep_motion trajectory: "plan", the plan's own pace (minimum-jerk in its joint-space parameter);
    # "palm", re-timed so that the moving palm covers its path at the minimum-jerk pace (one bell).
    ep_pace: str = "plan"
    bell_floor: float = 0.18  # b_floor as a fraction of the bell's peak: a hand at rest can start
    final_gain_per_s: float = 12.0  # k_final: slope of v_des near the EP, 1/s (shortens the settling tail)
    blend_s: float = 0.25  # duration of the weight hand-over between consecutive bases, s
    servo_glide_s: float = 1.0  # the servoed joints turn to a new point's set-points over this time, s
    combination: str = "vector_sum"  # or "winner_take_all"
    reach_tolerance_m: float = 0.02  # last control point: reached within this distance ...
    reach_speed_m_s: float = 0.05  # ... and below this palm speed
    # A step that touches holds its last point this long after reaching it, before the next step
    # (a touch is made, then held: a clap the next step opened at once was on the hands for 62 ms,
    # and a touch is judged held over at least its last 0.1 s, `evaluation.contact.TOUCH_MIN_HOLD_S`).
    touch_hold_s: float = 0.1
    via_tolerance_m: float = 0.06  # intermediate control points: passed within this distance
    timeout_s: float = 4.0  # per control point; then the subtask is abandoned
    lead_in_s: float = 0.25  # rest before subtask 1, s
    settle_s: float = 0.5  # rest after the last subtask, s
    # Hz: how often the field reads the hands and recomputes its forces, like a spinal reflex loop
    # (tens of ms; the plant steps at 1 kHz). Its outputs are a first-order hold between thoughts,
    # each thought aimed a period ahead by a forward model (system.forward_model). A whole number
    # of plant steps: 1000 / rate at 1 ms.
    field_rate_hz: float = 100.0
    # Orientation mode (the orientation issue): rotational basis fields turn and hold both palms
    # to the control points' palm orientations, and the forearm's rotation (wrist_pronation) is
    # released from its servo (kp 0; kd `released_wrist_damping` of its servo kd). False: paper
    # mode, the palm's position alone (subtasks that only turn the palm are not applicable).
    orientation_fields: bool = False
    # The rotational basis at each palm (law.BellLaw): its gain c_r (N m s/rad; the hand and
    # forearm about the forearm's axis weigh ~1.5e-3 kg m^2, so 0.2 follows w_des within ~10 ms),
    # the nominal duration of a turn, its bell floor and its final slope. Chosen on the Macarena:
    # turns of 0.5-1.0 s led the arm's own motion and the hand grazed the hip and the crossed
    # forearm by 1-5 mm (README).
    turn_gain_N_m_s_rad: float = 0.2
    turn_reach_time_s: float = 1.3
    turn_bell_floor: float = 0.18
    turn_final_gain_per_s: float = 12.0
    # Orientation mode: a subtask's last point is reached when the palm is also within this angle
    # of its orientation (and the elbow, where a field pulls it, within reach_tolerance_m), deg.
    turn_tolerance_deg: float = 5.0
    # Orientation mode: an intermediate point is passed when the palm is also within this angle of
    # its orientation, deg (a turn in place, as in 3-4, has nothing else to wait for).
    via_turn_tolerance_deg: float = 20.0
    # Orientation mode: the released forearm rotation's kd as a fraction of its servo's (0.15 N m s/rad).
    released_wrist_damping: float = 1.0
    servo_gains: PdGains = field(default_factory=force_field_servo_gains)
    # Servo set-points by joint type (both sides), degrees; joints not named are held at zero.
    servo_setpoint_deg: dict[str, float] = field(default_factory=dict)

    def validate(self) -> None:
        """Raises TaskError naming the field on a bad value (negative, NaN, unknown mode or joint type)."""
        check_numbers(self, ("field_gain_N_s_m", "reach_time_s", "final_gain_per_s", "reach_tolerance_m",
                             "reach_speed_m_s", "via_tolerance_m", "timeout_s", "field_rate_hz",
                             "turn_gain_N_m_s_rad", "turn_reach_time_s", "turn_final_gain_per_s", "turn_tolerance_deg",
                             "via_turn_tolerance_deg"))
        check_numbers(self, ("bell_floor", "turn_bell_floor", "released_wrist_damping", "blend_s", "servo_glide_s",
                             "lead_in_s", "settle_s", "touch_hold_s"), zero_allowed=True)
        if not isinstance(self.orientation_fields, bool):
            raise TaskError(None, "orientation_fields", f"expected true or false, got {self.orientation_fields!r}")
        if self.ep_motion not in EP_MOTIONS:
            raise TaskError(None, "ep_motion", f"unknown mode {self.ep_motion!r}; expected one of {EP_MOTIONS}")
        if self.ep_pace not in EP_PACES:
            raise TaskError(None, "ep_pace", f"unknown pace {self.ep_pace!r}; expected one of {EP_PACES}")
        if self.ep_motion == "trajectory" and self.control_points_path:
            raise TaskError(None, "ep_motion", "an EP trajectory follows the plan's postures; expected "
                            "control_points_path: \"\" (the IK plan or a posture file)")
        if self.reach_times not in REACH_TIMES:
            raise TaskError(None, "reach_times", f"unknown mode {self.reach_times!r}; expected one of {REACH_TIMES}")
        if self.combination not in COMBINATIONS:
            raise TaskError(None, "combination", f"unknown mode {self.combination!r}; expected one of {COMBINATIONS}")
        for name, angle in self.servo_setpoint_deg.items():
            if name not in JOINT_TYPES or not math.isfinite(angle):
                raise TaskError(None, f"servo_setpoint_deg.{name}",
                                f"expected a joint type with a finite angle (deg); joint types: {list(JOINT_TYPES)}")

    def field_law(self) -> BellLaw:
        """The position bases' constants."""
        return BellLaw(gain=self.field_gain_N_s_m, reach_time_s=self.reach_time_s, bell_floor=self.bell_floor,
                       final_gain_per_s=self.final_gain_per_s, combination=self.combination)

    def turn_law(self) -> BellLaw:
        """The rotational basis' constants."""
        return BellLaw(gain=self.turn_gain_N_m_s_rad, reach_time_s=self.turn_reach_time_s,
                       bell_floor=self.turn_bell_floor, final_gain_per_s=self.turn_final_gain_per_s,
                       combination=self.combination)

    def servo_gains_in_force(self) -> PdGains:
        """The servos' gains as run: `servo_gains`, with the forearm's rotation released in
        orientation mode (kp 0, kd a fraction of its own), since the rotational fields turn the palm."""
        if not self.orientation_fields:
            return self.servo_gains
        kp, kd = dict(self.servo_gains.type_kp), dict(self.servo_gains.type_kd)
        for name in RELEASED_JOINT_TYPES:
            kp[name], kd[name] = 0.0, self.released_wrist_damping * kd[name]
        overrides = [n for n in {**self.servo_gains.kp, **self.servo_gains.kd}
                     if joint_type(n) in RELEASED_JOINT_TYPES]
        if overrides:
            raise TaskError(None, "servo_gains", f"per-joint gains for {sorted(overrides)} conflict with "
                            "orientation_fields: true, which releases the forearm's rotation")
        return dataclasses.replace(self.servo_gains, type_kp=kp, type_kd=kd)

    def field_period_s(self, time_step_s: float) -> float:
        """The field's update period, checked to be a whole number of plant steps."""
        return reflex_period_s(self.field_rate_hz, time_step_s, "field_rate_hz")

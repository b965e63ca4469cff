"""The convergent force-field controller of paper Section 5: forces at the palms, EPs through control points.

Each control point x_i defines a basis field on the hand that reaches it,

    F_i(x, v) = c (v_des_i(x - x_i) - v),      v_des_i(e) = -(e / |e|) g_i(|e|),

with c the field gain (N s/m). The paper writes c (v_actual - v_desired); with c > 0 that field
pushes the hand away, so the sign is flipped here to the one that converges. The desired speed
g_i(d) makes a reach from rest a bell: over a basis' nominal reach (distance D_i, the hand's
distance from x_i when the basis is switched on, and duration T) it is the minimum-jerk speed
at the same remaining fraction of the distance,

    g_i(d) = min(k_final d, (D_i / T) max(b_floor, 30 tau^2 (1 - tau)^2)),
    with tau solving 1 - d / D_i = 10 tau^3 - 15 tau^4 + 6 tau^5,

where the floor b_floor lets a hand at rest start, and the linear part k_final d makes the EP a
stable, smooth end point. With c large against the arm's apparent mass, the hand follows v_des and
its speed traces the minimum-jerk bell (measured per subtask by `evaluate.bell_correlation`).

The EP moves through the subtask's control points with feedback: it moves on when the hand is
within the tolerance (and, at the last point, slower than the speed threshold); each control point
has a timeout, after which the subtask is abandoned (not reached) and the dance goes on. Bases are
combined by vector summation (the paper's choice): for `blend_s` after a switch the previous and the
new basis act together with smoothly shifting weights, so the EP, their weighted mean, glides from
one point to the next; `winner_take_all` instead applies only the basis of larger weight. The hand
that is not dancing is held by a linear basis at the last point it reached.

Waist and neck are held at neutral by strong gravity-compensated PD servos; the wrists and the
humeral (shoulder) rotation are servoed too, to set-points given per control point in the data
(at each goal, the joint-torque key posture's values): with the rotation free, the hand force
leaves the elbow's swivel unconstrained and the forearm rolled 19 cm into the torso (measured).
The set-points glide to a new point's values by a smoothstep over `servo_glide_s` and then rest
(a first-order glide, which starts with a jump in set-point velocity, made 5-12 ten times jerkier).
Shoulder flexion, abduction and the elbow get gravity compensation (so the field does not carry the
arm's weight: a documented choice) and light joint damping only, and move under the hand force.

Per-step cost is kept low (`make bench`): one discrete update per plant step computes the palms'
kinematics (one compiled call, `palm_kinematics`, built from the plant's own joint frames: the
five pydrake calls it replaces cost ~30 us a step), the transitions with scalar arithmetic (no
small numpy calls) and each hand's force and EP (one compiled call, `_field_force.hand_force`, the
law of `basis_force` and `combine_bases` below, which stay as its readable, tested reference), and
stores them in one discrete state group, which a Demultiplexer splits for the servos and loggers
in C++; only the force list is built in Python, from that state. Forces computed from the state
x_k act on the step from x_k+1 (one 1 ms step later, like a fast reflex loop). Measured and kept:
an unrestricted update serving the force list from an abstract state (no delay) was 10% slower for
the whole dance (it invalidates the whole diagram's state-dependent caches once more per step).
The servos' gravity torques are computed in the same update (compiled, `gravity`, from the plant's
bodies) at the positions one step ahead, q + dt v, since they act on the next step: an
InverseDynamics system cost 12% of a step, and the prediction keeps them within O(dt^2) of g(q).
"""

import math
import pathlib
from dataclasses import dataclass, field

import numpy as np
from pydrake.common.cpp_param import List
from pydrake.common.value import Value
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce_
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.primitives import Demultiplexer, MatrixGain

from adonis_drake import _field_force
from adonis_drake.gravity import GravityCompensation
from adonis_drake.model import HANDS, JOINT_NAMES, NUM_DOF, Adonis, positions_from_mapping
from adonis_drake.palm_kinematics import PalmKinematics
from adonis_drake.ports import ControllerPorts
from adonis_drake.servos import JOINT_TYPES, PdGains, add_gravity_compensated_pd, joint_type
from adonis_drake.tasks import REPO_ROOT, Task, TaskError, load_yaml_typed

DEFAULT_CONTROL_POINTS_PATH = REPO_ROOT / "tasks" / "macarena_force_field.yaml"
COMBINATIONS = ("vector_sum", "winner_take_all")
_MIN_JERK_PEAK = 1.875  # peak of 30 tau^2 (1 - tau)^2


def _force_field_servo_gains() -> PdGains:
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
class ControlPoint:
    """One control point (basis field EP) of a subtask."""

    # "goal": the subtask's goal (landmark + offset, or the palm of the goal posture by forward
    # kinematics); "torso": the point p_T_m given here, in the torso frame (m).
    kind: str = "goal"
    p_T_m: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    note: str = ""
    # Set-points (degrees, by joint type, e.g. shoulder_rotation) of the moving arm's servoed
    # joints from this point on; the arm keeps them until they are set again.
    arm_servo_deg: dict[str, float] = field(default_factory=dict)


@dataclass
class SubtaskControlPoints:
    """The control points of one subtask, in order; the last is the subtask's goal."""

    subtask: int = 0
    points: list[ControlPoint] = field(default_factory=list)


@dataclass
class ForceFieldControlPoints:
    """The control-point file of the force-field controller."""

    source: str = ""
    not_applicable: list[int] = field(default_factory=list)  # subtasks the field cannot do
    not_applicable_reason: str = ""
    subtasks: list[SubtaskControlPoints] = field(default_factory=list)


@dataclass
class ForceFieldConfig:
    """Configuration of the force-field controller (SI units)."""

    control_points_path: str = str(DEFAULT_CONTROL_POINTS_PATH)
    field_gain_N_s_m: float = 40.0  # c: about 15-40x the arm's apparent mass at the hand per second
    reach_time_s: float = 1.0  # T: nominal duration of a basis' reach
    bell_floor: float = 0.18  # b_floor as a fraction of the bell's peak: a hand at rest can start
    final_gain_per_s: float = 12.0  # k_final: slope of v_des near the EP, 1/s (shortens the settling tail)
    blend_s: float = 0.25  # duration of the weight hand-over between consecutive bases
    servo_glide_s: float = 1.0  # s: the servoed joints turn to a new point's set-points over the nominal reach time
    combination: str = "vector_sum"  # or "winner_take_all"
    reach_tolerance_m: float = 0.02  # last control point: reached within this distance ...
    reach_speed_m_s: float = 0.05  # ... and below this palm speed
    via_tolerance_m: float = 0.06  # intermediate control points: passed within this distance
    timeout_s: float = 4.0  # per control point; then the subtask is abandoned
    lead_in_s: float = 0.25  # rest before subtask 1, s
    settle_s: float = 0.5  # rest after the last subtask, s
    servo_gains: PdGains = field(default_factory=_force_field_servo_gains)
    # Servo set-points by joint type (both sides), degrees; joints not named are held at zero.
    servo_setpoint_deg: dict[str, float] = field(default_factory=dict)

    def validate(self, path: str = "<force-field config>") -> None:
        """Raises TaskError on a bad value (negative, NaN, unknown mode)."""
        for name in ("field_gain_N_s_m", "reach_time_s", "final_gain_per_s", "reach_tolerance_m",
                     "reach_speed_m_s", "via_tolerance_m", "timeout_s"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise TaskError(path, name, f"expected a finite number > 0, got {value!r}")
        for name in ("bell_floor", "blend_s", "servo_glide_s", "lead_in_s", "settle_s"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise TaskError(path, name, f"expected a finite number >= 0, got {value!r}")
        if self.combination not in COMBINATIONS:
            raise TaskError(path, "combination", f"unknown mode {self.combination!r}; expected one of {COMBINATIONS}")


@dataclass
class FieldSubtask:
    """One applicable subtask of the force-field plan."""

    id: int
    hand: str
    points_W: list[np.ndarray]  # control points in the world frame, the last is the goal
    notes: list[str]
    servo_targets: list[list[tuple[int, float]]] = field(default_factory=list)  # per point: (joint index, rad)


@dataclass
class ForceFieldPlan:
    """What the controller executes: the applicable subtasks and their control points."""

    subtasks: list[FieldSubtask]
    not_applicable: list[int]
    hold_W: dict[str, np.ndarray]  # where each palm is held before it first moves (the start pose)


def load_control_points(path: pathlib.Path | str = DEFAULT_CONTROL_POINTS_PATH) -> ForceFieldControlPoints:
    """Loads and checks the control-point file (kinds, sizes, finite numbers)."""
    points = load_yaml_typed(path, ForceFieldControlPoints)
    for k, sub in enumerate(points.subtasks):
        if not sub.points:
            raise TaskError(path, f"subtasks[{k}].points", "expected at least one control point")
        for j, cp in enumerate(sub.points):
            where = f"subtasks[{k}].points[{j}]"
            if cp.kind not in ("goal", "torso"):
                raise TaskError(path, f"{where}.kind", f"unknown kind {cp.kind!r}; expected 'goal' or 'torso'")
            if len(cp.p_T_m) != 3 or not all(isinstance(x, (int, float)) and math.isfinite(x) for x in cp.p_T_m):
                raise TaskError(path, f"{where}.p_T_m", f"expected 3 finite numbers (m), got {cp.p_T_m!r}")
        if sub.points[-1].kind != "goal":
            raise TaskError(path, f"subtasks[{k}].points", "the last control point must be the goal (kind: goal)")
    return points


def make_force_field_plan(task: Task, points: ForceFieldControlPoints, adonis: Adonis,
                          path: pathlib.Path | str = DEFAULT_CONTROL_POINTS_PATH) -> ForceFieldPlan:
    """Resolves every control point to the world frame at the neutral posture (waist and neck servoed there)."""
    plant = adonis.plant
    context = plant.CreateDefaultContext()
    X_WT = adonis.torso_frame().CalcPoseInWorld(context)
    by_id = {s.subtask: s for s in points.subtasks}
    out = []
    for s in task.subtasks:
        if s.id in points.not_applicable:
            continue
        if s.id not in by_id:
            raise TaskError(path, "subtasks", f"no control points for subtask {s.id} (and it is not in not_applicable)")
        points_W, notes = [], []
        for cp in by_id[s.id].points:
            if cp.kind == "torso":
                points_W.append(X_WT.multiply(np.array(cp.p_T_m, dtype=float)))
            elif s.goal.kind == "joint_posture":
                plant.SetPositions(context, positions_from_mapping(s.goal.joints_deg, degrees=True))
                points_W.append(adonis.palm_frame(s.hand).CalcPoseInWorld(context).translation().copy())
                plant.SetPositions(context, np.zeros(NUM_DOF))
            else:
                p_TL = adonis.landmark_frame(s.goal.landmark).CalcPose(context, adonis.torso_frame()).translation()
                points_W.append(X_WT.multiply(p_TL + np.asarray(s.goal.offset_T_m, dtype=float)))
            notes.append(cp.note)
        targets = []
        for j, cp in enumerate(by_id[s.id].points):
            point_targets = []
            for name, angle in cp.arm_servo_deg.items():
                full = f"{s.hand}_{name}"
                if full not in JOINT_NAMES or not math.isfinite(angle):
                    raise TaskError(path, f"subtask {s.id} points[{j}].arm_servo_deg.{name}",
                                    f"expected an arm joint type with a finite angle, valid: {list(JOINT_TYPES[6:])}")
                point_targets.append((JOINT_NAMES.index(full), math.radians(angle)))
            targets.append(point_targets)
        out.append(FieldSubtask(id=s.id, hand=s.hand, points_W=points_W, notes=notes, servo_targets=targets))
    plant.SetPositions(context, np.zeros(NUM_DOF))
    hold = {h: adonis.palm_frame(h).CalcPoseInWorld(context).translation().copy() for h in HANDS}
    return ForceFieldPlan(subtasks=out, not_applicable=sorted(points.not_applicable), hold_W=hold)


def _bell_table(n: int = 401) -> list[float]:
    """Minimum-jerk speed shape 30 tau^2 (1 - tau)^2 tabulated against the remaining fraction rho."""
    tau = np.linspace(0.0, 1.0, 20001)
    progress = 10 * tau**3 - 15 * tau**4 + 6 * tau**5
    rho = np.linspace(0.0, 1.0, n)
    tau_at = np.interp(1.0 - rho, progress, tau)
    return [float(x) for x in 30 * tau_at**2 * (1 - tau_at) ** 2]


def desired_speed(d: float, D: float, config: ForceFieldConfig, table: list[float]) -> float:
    """g(d): the desired palm speed at distance d from the EP of a basis switched on at distance D."""
    linear = config.final_gain_per_s * d
    if D <= 1e-9:
        return linear
    rho = d / D
    if rho >= 1.0:
        shape = table[-1]
    else:
        x = rho * (len(table) - 1)
        i = int(x)
        shape = table[i] + (table[i + 1] - table[i]) * (x - i)
    shape = max(shape, config.bell_floor * _MIN_JERK_PEAK)
    return min(linear, D / config.reach_time_s * shape)


def basis_force(p, v, ep, D, config: ForceFieldConfig, table, linear_only: bool = False):
    """F = c (v_des(p - ep) - v) for one basis, as a list of three floats (world frame, N)."""
    ex, ey, ez = p[0] - ep[0], p[1] - ep[1], p[2] - ep[2]
    d = math.sqrt(ex * ex + ey * ey + ez * ez)
    if d > 1e-12:
        g = config.final_gain_per_s * d if linear_only else desired_speed(d, D, config, table)
        s = -g / d
        vx, vy, vz = s * ex, s * ey, s * ez
    else:
        vx = vy = vz = 0.0
    c = config.field_gain_N_s_m
    return [c * (vx - v[0]), c * (vy - v[1]), c * (vz - v[2])]


def combine_bases(f_prev, f_cur, ep_prev, ep_cur, w: float, mode: str):
    """(force, EP) of two bases with weights (1 - w, w): their vector sum, or the winner's alone."""
    if mode == "vector_sum":
        u = 1.0 - w
        return ([u * f_prev[0] + w * f_cur[0], u * f_prev[1] + w * f_cur[1], u * f_prev[2] + w * f_cur[2]],
                [u * ep_prev[0] + w * ep_cur[0], u * ep_prev[1] + w * ep_cur[1], u * ep_prev[2] + w * ep_cur[2]])
    return (list(f_cur), list(ep_cur)) if w >= 0.5 else (list(f_prev), list(ep_prev))


def field_parameters(config: ForceFieldConfig, table: list[float]) -> np.ndarray:
    """The packed constants of `_field_force.hand_force` (layout in `_field_force.c`)."""
    return np.array([config.field_gain_N_s_m, config.final_gain_per_s, config.reach_time_s,
                     config.bell_floor * _MIN_JERK_PEAK, float(config.combination == "winner_take_all"),
                     float(len(table)), *table])


def _smoothstep(x: float) -> float:
    if x <= 0.0:
        return 0.0
    if x >= 1.0:
        return 1.0
    return x * x * (3.0 - 2.0 * x)


# Layout of the controller's one numeric state group (one read and a few slice writes per step; a
# Demultiplexer serves the pieces to the servos and loggers from C++; the force-list output reads
# the forces from it).
_XD = 0  # 0..39: the servos' desired state [q_d; v_d]
_F = 40  # 40..45: the forces at the right and left palm, world frame, N (as in the force list)
_EP = 46  # 46..51: the equilibrium points of the right and left hand, world frame, m
_CP = 52  # the index of the current control point in its subtask (-1 when none)
_SUBTASK = 53  # the active subtask id (0 before the first and after the last)
_BOOK = 54  # 54..: the bookkeeping, indexed from here by the names below
# Bookkeeping, read each step as one short list `s` of Python floats (a list of floats converts
# to or from numpy at ~50 ns a number: the whole state would cost ~8 us a step, these 37 ~2 us).
_K, _J, _T_ACT = 0, 1, 2  # plan subtask index, control point index, activation time of the point
_PREV = 3  # 3..5: previous basis point of the moving hand
_D_CUR, _D_PREV = 6, 7  # distance at activation of the current / previous basis
_HOLD = {"right": 8, "left": 11}  # 8..10, 11..13: where the resting hands are held
_DONE_T = 14  # time the last subtask ended (-1 while dancing)
_STARTED = 15
_TIMEOUTS = 16
_SERVO_FROM = 17  # 17..36: the servo set-points (positions) when the current point was switched on
_BOOK_SIZE = _SERVO_FROM + NUM_DOF
_G = _BOOK + _BOOK_SIZE  # ..+20: the servos' gravity torques -tau_g(q), N m (JOINT_NAMES order)
_STATE_SIZE = _G + NUM_DOF
# The Demultiplexer's outputs: (name, size), in state order.
# The EPs, the control point index and the active subtask are one part, logged by one logger
# (each logger costs ~3% of a step).
STATE_PARTS = (("servo_desired_state", 2 * NUM_DOF), ("palm_forces", 6), ("trace", 8), ("bookkeeping", _BOOK_SIZE),
               ("servo_gravity", NUM_DOF))


class ForceFieldController(LeafSystem):
    """Applies convergent force fields at both palms and sequences their EPs (see module docstring)."""

    def __init__(self, adonis: Adonis, plan: ForceFieldPlan, config: ForceFieldConfig,
                 servo_setpoint: np.ndarray | None = None):
        super().__init__()
        config.validate()
        servo_setpoint = np.zeros(NUM_DOF) if servo_setpoint is None else np.asarray(servo_setpoint, dtype=float)
        self._plan = plan
        self._config = config
        self._table = _bell_table()
        plant = adonis.plant
        self._frames = [adonis.palm_frame(h) for h in HANDS]
        self._time_step = plant.time_step()
        self._n_subtasks = len(plan.subtasks)
        self._points = [[[float(x) for x in p] for p in sub.points_W] for sub in plan.subtasks]
        self._hand_index = [HANDS.index(sub.hand) for sub in plan.subtasks]
        self._ids = [float(sub.id) for sub in plan.subtasks]
        # Servo targets in force at each control point: the latest set at or before it.
        self._active_servo_targets = []
        for sub in plan.subtasks:
            current: dict[int, float] = {}
            per_point = []
            for point_targets in sub.servo_targets:
                current.update(dict(point_targets))
                per_point.append(sorted(current.items()))
            self._active_servo_targets.append(per_point)
        # The force objects are built once; each step only their forces are replaced.
        self._forces = []
        for frame in self._frames:
            f = ExternallyAppliedSpatialForce_[float]()
            f.body_index = frame.body().index()
            f.p_BoBq_B = frame.GetFixedPoseInBodyFrame().translation()
            f.F_Bq_W = SpatialForce(np.zeros(3), np.zeros(3))
            self._forces.append(f)
        self._zero3 = np.zeros(3)
        # Both palms' p_WP and v_WP in one compiled call (five pydrake calls cost ~30 us a step).
        self._palm_kinematics = PalmKinematics(plant, self._frames)
        self._hand_force = _field_force.hand_force
        # The servos' g(q), compiled from the plant's bodies (InverseDynamics cost 12% of a step).
        self._gravity = GravityCompensation(plant)
        self._field_params = field_parameters(config, self._table)
        self._state_port = self.DeclareVectorInputPort("plant_state", 2 * NUM_DOF)
        x0 = np.zeros(_STATE_SIZE)
        x0[_XD:_XD + NUM_DOF] = servo_setpoint
        x0[_EP:_EP + 6] = np.concatenate([plan.hold_W["right"], plan.hold_W["left"]])
        x0[_CP] = -1.0
        x0[_BOOK + _DONE_T] = -1.0
        for h in HANDS:
            x0[_BOOK + _HOLD[h]:_BOOK + _HOLD[h] + 3] = plan.hold_W[h]
        x0[_BOOK + _SERVO_FROM:_BOOK + _SERVO_FROM + NUM_DOF] = servo_setpoint
        self._state = self.DeclareDiscreteState(x0)
        self.DeclarePeriodicDiscreteUpdateEvent(self._time_step, 0.0, self._update)
        self.DeclareInitializationDiscreteUpdateEvent(self._initialize_gravity)
        self.DeclareAbstractOutputPort(
            "spatial_forces", lambda: Value[List[ExternallyAppliedSpatialForce_[float]]](), self._calc_forces,
            prerequisites_of_calc={self.discrete_state_ticket(self._state)})
        self.DeclareStateOutputPort("controller_state", self._state)

    def _state_in(self, root_context) -> np.ndarray:
        """This controller's numeric state in a diagram context (read-only view)."""
        return self.GetMyContextFromRoot(root_context).get_discrete_state(self._state).get_value()

    def palm_forces_W(self, root_context) -> np.ndarray:
        """The 6 palm forces (right, left; world frame, N) the last update stored."""
        return self._state_in(root_context)[_F:_F + 6].copy()

    # ----- the per-step update (scalar Python floats throughout: small numpy calls cost more) -----
    def _activate(self, s: list, k: int, j: int, t: float, p_W: list, servo_q: list) -> None:
        """Switch on control point j of plan subtask k; the basis it replaces becomes the previous one,
        and the servo set-points `servo_q` (positions, now) become where their glide starts."""
        points = self._points[k]
        hand = self._hand_index[k]
        if j == 0:
            h0 = _HOLD[HANDS[hand]]
            s[_PREV:_PREV + 3] = s[h0:h0 + 3]
            s[_D_PREV] = 0.0
        else:
            s[_PREV:_PREV + 3] = points[j - 1]
            s[_D_PREV] = s[_D_CUR]
        target = points[j]
        p = p_W[hand]
        s[_D_CUR] = math.sqrt((p[0] - target[0]) ** 2 + (p[1] - target[1]) ** 2 + (p[2] - target[2]) ** 2)
        s[_K], s[_J], s[_T_ACT] = float(k), float(j), t
        s[_SERVO_FROM:_SERVO_FROM + NUM_DOF] = servo_q

    def _calc_forces(self, context, output):
        """The force list for the plant, from the forces the last update stored."""
        x = context.get_discrete_state_vector().value()
        right, left = self._forces
        right.F_Bq_W = SpatialForce(self._zero3, x[_F:_F + 3])
        left.F_Bq_W = SpatialForce(self._zero3, x[_F + 3:_F + 6])
        output.set_value(self._forces)

    def _initialize_gravity(self, context, discrete_state):
        """The servos' gravity torques for the first step, at the initial positions."""
        self._gravity(self._state_port.Eval(context), 0.0, discrete_state.get_mutable_value(), _G)

    def _update(self, context, discrete_state):
        # One state group: the context's and the update's values are reached in one call each
        # (get_discrete_state_vector(), get_mutable_value()); each pybind call costs ~1 us here.
        x = context.get_discrete_state_vector().value()
        s = x[_BOOK:_G].tolist()
        changed = False
        t = context.get_time()
        x_plant = self._state_port.Eval(context)
        p_W, v_W = self._palm_kinematics(x_plant)
        cfg = self._config
        n = self._n_subtasks
        if s[_STARTED] < 0.5 and t >= cfg.lead_in_s - 0.5 * self._time_step:
            s[_STARTED] = 1.0
            self._activate(s, 0, 0, t, p_W, x[_XD:_XD + NUM_DOF].tolist())
            changed = True
        k = int(s[_K])
        moving = -1
        if s[_STARTED] > 0.5 and k < n:
            points = self._points[k]
            hand = self._hand_index[k]
            j = int(s[_J])
            target = points[j]
            p, v = p_W[hand], v_W[hand]
            dist = math.sqrt((p[0] - target[0]) ** 2 + (p[1] - target[1]) ** 2 + (p[2] - target[2]) ** 2)
            final = j == len(points) - 1
            if final:
                arrived = (dist < cfg.reach_tolerance_m
                           and math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]) < cfg.reach_speed_m_s)
            else:
                arrived = dist < cfg.via_tolerance_m
            timed_out = t - s[_T_ACT] > cfg.timeout_s
            if arrived or timed_out:
                changed = True
                servo_q = x[_XD:_XD + NUM_DOF].tolist()
            if arrived and not final:
                self._activate(s, k, j + 1, t, p_W, servo_q)
            elif arrived or timed_out:
                h0 = _HOLD[HANDS[hand]]
                s[h0:h0 + 3] = points[-1] if arrived else target
                if timed_out:
                    s[_TIMEOUTS] += 1.0
                if k + 1 < n:
                    self._activate(s, k + 1, 0, t, p_W, servo_q)
                else:
                    s[_K] = float(n)
                    s[_DONE_T] = t
            k = int(s[_K])
            if k < n:
                moving = self._hand_index[k]
        # Each hand's force and EP by the compiled `_field_force.hand_force`: the law of
        # basis_force / combine_bases above, evaluated in the same order (a test compares them).
        hand_force, params = self._hand_force, self._field_params
        elapsed = t - s[_T_ACT]
        blending = False
        fe = []
        for i in range(2):
            if i == moving:
                cur = self._points[k][int(s[_J])]
                blending = elapsed <= cfg.blend_s + 1.5 * self._time_step  # incl. the step w reaches 1
                w = _smoothstep(elapsed / cfg.blend_s) if cfg.blend_s > 0 else 1.0
                # Both bases act while the weights shift (w < 1); afterwards only the current one.
                fe.append(hand_force(params, p_W[i], v_W[i], cur, s[_D_CUR], s[_PREV:_PREV + 3], s[_D_PREV], w))
            else:
                h0 = _HOLD[HANDS[i]]
                fe.append(hand_force(params, p_W[i], v_W[i], s[h0:h0 + 3], 0.0, None, 0.0, 1.0))
        (f0, f1, f2, e0, e1, e2), (g0, g1, g2, d0, d1, d2) = fe
        active = moving >= 0
        # Drake hands `discrete_state` in holding the current values: only what changed is written, by
        # slices of one numpy view (a Python list of floats converts at ~50 ns a number).
        out = discrete_state.get_mutable_value()
        out[_F:_F + 6] = (f0, f1, f2, g0, g1, g2)
        # The servos' gravity torques for the step these set-points act on: at q + dt v, the
        # positions one step ahead to first order (a step late they would lag by dt v).
        self._gravity(x_plant, self._time_step, out, _G)
        if changed or blending:
            out[_EP:_EP + 6] = (e0, e1, e2, d0, d1, d2)
        if changed:
            out[_BOOK:_G] = s
            out[_SUBTASK] = self._ids[k] if active else 0.0
            out[_CP] = s[_J] if active else -1.0
        if active and elapsed <= cfg.servo_glide_s + 1.5 * self._time_step:
            # The moving arm's servoed joints turn smoothly (smoothstep over servo_glide_s) from
            # their set-points at the switch to the values set at this control point or an
            # earlier one of the subtask; once there, nothing is written.
            u = _smoothstep(elapsed / cfg.servo_glide_s) if cfg.servo_glide_s > 0 else 1.0
            for index, target in self._active_servo_targets[k][int(s[_J])]:
                start = s[_SERVO_FROM + index]
                out[_XD + index] = start + u * (target - start)

    # ----- for the run loop -----
    def stop_time(self, root_context) -> float | None:
        """When the simulation should end (last subtask done + settle), or None while dancing."""
        s = self._state_in(root_context)[_BOOK:]
        return None if s[_DONE_T] < 0 else float(s[_DONE_T] + self._config.settle_s)

    def timeouts(self, root_context) -> int:
        """How many control points timed out so far."""
        return int(self._state_in(root_context)[_BOOK + _TIMEOUTS])

    def servo_setpoints(self, root_context) -> np.ndarray:
        """The servos' position set-points now (20, rad, JOINT_NAMES order)."""
        return self._state_in(root_context)[:NUM_DOF].copy()

    def active_point(self, root_context) -> tuple[int, int, float]:
        """(active subtask id or 0, control point index or -1, time the point was switched on, s)."""
        x = self._state_in(root_context)
        return int(x[_SUBTASK]), int(x[_CP]), float(x[_BOOK + _T_ACT])

    @property
    def plan(self) -> ForceFieldPlan:
        return self._plan

    @property
    def max_duration_s(self) -> float:
        """An upper bound of the run's duration: every control point timing out."""
        n_points = sum(len(s.points_W) for s in self._plan.subtasks)
        return self._config.lead_in_s + n_points * (self._config.timeout_s + self._time_step) + self._config.settle_s


def add_force_field_controller(builder: DiagramBuilder, adonis: Adonis, task: Task, config: ForceFieldConfig):
    """Adds the field controller, the gravity-compensated servos, and wires both into the plant."""
    points = load_control_points(config.control_points_path)
    plan = make_force_field_plan(task, points, adonis, config.control_points_path)
    q_set = positions_from_mapping({n: config.servo_setpoint_deg.get(joint_type(n), 0.0) for n in JOINT_NAMES},
                                   degrees=True)
    controller = builder.AddNamedSystem("force_field", ForceFieldController(adonis, plan, config, q_set))
    builder.Connect(adonis.plant.get_state_output_port(), controller.get_input_port(0))
    builder.Connect(controller.GetOutputPort("spatial_forces"), adonis.plant.get_applied_spatial_force_input_port())
    parts = builder.AddNamedSystem("force_field_state", Demultiplexer([size for _, size in STATE_PARTS]))
    builder.Connect(controller.GetOutputPort("controller_state"), parts.get_input_port())
    part = {name: parts.get_output_port(i) for i, (name, _) in enumerate(STATE_PARTS)}
    # Choice: the servos' g(q) from the field's update (compiled, at the predicted next positions),
    # not an InverseDynamics system: that cost 12% of a step.
    servo = add_gravity_compensated_pd(builder, adonis, config.servo_gains, name="servo",
                                       gravity=part["servo_gravity"])
    builder.Connect(part["servo_desired_state"], servo.desired_state)
    builder.Connect(servo.actuation, adonis.plant.get_actuation_input_port())
    ep_columns = [f"{h}_ep_{a}" for h in HANDS for a in "xyz"]
    # The active-subtask port of the controller contract: the trace's last element (evaluated only
    # by whoever connects it; the trace logger records it anyway).
    active_subtask = builder.AddNamedSystem("active_subtask_of_trace", MatrixGain(np.eye(8)[7:8]))
    builder.Connect(part["trace"], active_subtask.get_input_port())
    return ControllerPorts(active_subtask=active_subtask.get_output_port(),
                           end_s=controller.max_duration_s,
                           logged={"trace": (part["trace"], ep_columns + ["control_point", None])},
                           subtask_logged_as=("trace", 7),
                           stop_time=controller.stop_time,
                           final_targets_W={s.id: s.points_W[-1] for s in plan.subtasks},
                           not_applicable=plan.not_applicable)

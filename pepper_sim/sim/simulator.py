"""Pepper in MuJoCo: load the scene, command the arm joints through the safety layer, step, replay.

A trajectory is a sequence of frame targets (T, 10) over ``ARM_JOINTS`` at ``fps`` frames per
second. Frame k is reached at time (k + 1) / fps; between frames the reference is linear, starting
from the current command (``home`` after ``reset``), and every physics step (fixed timestep of the
model) sends it with velocity feed-forward: ctrl = r + (kv / kp) dr/dt, clipped to ctrlrange (the
servo law of `pepper_sim.robot.mjcf_servo`). The whole segment runs in C through ``mujoco.rollout``;
the measured joints are sampled at the frame times.

The model is monitored with sensors added at load time: one ``jointactuatorfrc`` per arm joint
(servo plus gravity compensation: peak force / effort), one ``framepos`` per arm site (the measured
planar angles) and one ``contact`` sensor per pair "arm subtree vs a robot body outside both arms
that has collision geoms" and "left arm vs right arm" (self-collisions).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, replace
from pathlib import Path

import mujoco
import numpy as np
from mujoco import rollout

from pepper_sim.errors import PepperSimError, SimulationError
from pepper_sim.files.motion_file import FPS
from pepper_sim.retarget.frontal import joint_qpos_addresses, sites_to_planar
from pepper_sim.retarget.solve3d import clear_path
from pepper_sim.robot.joints import ARM_JOINTS, HAND_JOINTS, SITES, scene_path
from pepper_sim.sim.safety import FilteredCommand, SafetyFilter, SafetyLimits, SafetyReport, clip
from validation import NON_NEGATIVE, POSITIVE, Validated, checked, number

HOME_KEY = "home"
SITE_ORDER = (*SITES["L"], *SITES["R"])  # the order of `pepper_sim.retarget.frontal.sites_to_planar`
_FORCE_PREFIX, _CONTACT_PREFIX, _SITE_PREFIX = "safety/force/", "safety/contact/", "measure/site/"


@dataclass(frozen=True)
class LeadIn(Validated):
    """How ``replay`` moves from the current pose to a trajectory's first frame."""

    error = PepperSimError

    # Fraction of each velocity limit moved at on average (the passive damping eats the effort near full speed).
    speed: float = checked(0.25, number(0.0, 1.0, low_open=True))
    min_s: float = checked(0.3, POSITIVE)  # s, shortest move (small moves too must start gently)
    hold_s: float = checked(0.3, NON_NEGATIVE)  # s holding the first pose before frame 0, for the servos to settle
    # Frames per second of the lead-in (fine, so the ease stays smooth at the servos).
    rate: float = checked(100.0, POSITIVE)


@dataclass(frozen=True)
class ReplayResult:
    """What one replayed trajectory did (frame arrays are (T, ...), joints in ``ARM_JOINTS`` order)."""

    fps: float  # frame rate of the targets
    commanded_rad: np.ndarray  # (T, 10) what reached the motors after the safety layer
    measured_rad: np.ndarray  # (T, 10) joint positions at each frame's time
    planar_deg: np.ndarray  # (T, 4) measured planar angles (inverse retargeting of the sites)
    arm_up: np.ndarray  # (T, 2) bool, measured wrist above elbow (left, right)
    frontal_deg: np.ndarray  # (T, 4) the same sites in the frontal representation (full-circle shoulders)
    tracking_rms_deg: np.ndarray  # (10,) RMS of commanded - measured over the frames
    tracking_max_deg: np.ndarray  # (10,) max |commanded - measured| over the frames
    safety: SafetyReport  # what the safety layer had to change, and what touched
    qpos: np.ndarray  # (S + 1, nq) full state positions at the start and after every physics step
    step_dt: float  # physics timestep (s)
    lead_in_s: float = 0.0  # seconds of the move from the start pose to frame 0 that precede the frames
    hand_open: np.ndarray | None = None  # (T, 2) bool measured hands open (LHand, RHand > 0.5), where hands were driven
    hand_commanded: np.ndarray | None = None  # (T, 2) the hand targets that passed the hands' safety filter

    @property
    def duration(self) -> float:
        """Simulated seconds covered by ``qpos`` (lead-in included)."""
        return (len(self.qpos) - 1) * self.step_dt


def _subtree(parent: np.ndarray, root: int) -> set[int]:
    out = {root}
    for b in range(root + 1, len(parent)):  # MuJoCo numbers children after their parents
        if parent[b] in out:
            out.add(b)
    return out


def _monitor_pairs(model: mujoco.MjModel) -> list[tuple[str, str, str, bool]]:
    """(sensor suffix, arm subtree root, other body, other is a whole subtree) for every pair to watch."""
    parent = model.body_parentid
    arm_root = {}
    for side in ("L", "R"):
        jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, f"{side}ShoulderPitch")
        arm_root[side] = int(model.jnt_bodyid[jid])
    robot_root = arm_root["L"]
    while parent[robot_root] != 0:
        robot_root = int(parent[robot_root])
    arms = _subtree(parent, arm_root["L"]) | _subtree(parent, arm_root["R"])
    body_names = {b: mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, b) for b in range(model.nbody)}
    colliding = (model.geom_contype != 0) | (model.geom_conaffinity != 0)
    bodies = sorted(b for b in _subtree(parent, robot_root) - arms if np.any(colliding[model.geom_bodyid == b]))
    lname, rname = body_names[arm_root["L"]], body_names[arm_root["R"]]
    pairs = [(f"{lname}/{rname}", lname, rname, True)]
    for side_root in (lname, rname):
        pairs += [(f"{side_root}/{body_names[b]}", side_root, body_names[b], False) for b in bodies]
    return pairs


def _load(scene: str | Path | None) -> tuple[mujoco.MjModel, list[str]]:
    path = Path(scene) if scene is not None else scene_path()
    if not path.is_file():
        raise FileNotFoundError(f"{path}: scene file not found")
    spec = mujoco.MjSpec.from_file(str(path))
    plain = spec.compile()
    for joint in ARM_JOINTS:
        spec.add_sensor(name=_FORCE_PREFIX + joint, type=mujoco.mjtSensor.mjSENS_JOINTACTFRC,
                        objtype=mujoco.mjtObj.mjOBJ_JOINT, objname=joint)
    for site in SITE_ORDER:
        spec.add_sensor(name=_SITE_PREFIX + site, type=mujoco.mjtSensor.mjSENS_FRAMEPOS,
                        objtype=mujoco.mjtObj.mjOBJ_SITE, objname=site)
    pairs = _monitor_pairs(plain)
    for suffix, arm, other, subtree in pairs:
        spec.add_sensor(name=_CONTACT_PREFIX + suffix, type=mujoco.mjtSensor.mjSENS_CONTACT,
                        objtype=mujoco.mjtObj.mjOBJ_XBODY, objname=arm,
                        reftype=mujoco.mjtObj.mjOBJ_XBODY if subtree else mujoco.mjtObj.mjOBJ_BODY,
                        refname=other, intprm=[1, 0, 1])  # data="found", reduce="none", num=1
    return spec.compile(), [pair[0] for pair in pairs]


@dataclass(frozen=True)
class _Plan:
    """One trajectory ready for the physics: filtered frames and per-step controls."""

    cmd: FilteredCommand  # the safety filter's output over all frames (lead-in included)
    knots: np.ndarray  # (F + 1,) s, start and frame times
    ctrl: np.ndarray  # (S, nu) control of every physics step
    skip: int  # lead-in frames
    fps: float  # frame rate of the trajectory proper
    hands: np.ndarray | None = None  # (T, 2) filtered hand targets of the frames proper, when the hands are driven
    hand_clamped: np.ndarray | None = None  # (2,) int, frames of the hand targets outside the hands' range


def _columns(addresses: np.ndarray) -> slice | np.ndarray:
    """Column addresses as a slice where they are consecutive (columns read as views, not copies)."""
    if len(addresses) and np.array_equal(addresses, np.arange(addresses[0], addresses[0] + len(addresses))):
        return slice(int(addresses[0]), int(addresses[0]) + len(addresses))
    return addresses


def _check_fps(fps: float) -> None:
    if not (isinstance(fps, int | float) and np.isfinite(fps) and fps > 0):
        raise PepperSimError(f"field 'fps': must be a positive number, got {fps!r}")


class PepperSimulator:
    """The scene with Pepper, its arm actuators behind a ``SafetyFilter``."""

    def __init__(self, scene: str | Path | None = None, limits: SafetyLimits | None = None,
                 lead_in: LeadIn | None = None) -> None:
        self.model, self.contact_pairs = _load(scene)
        self.lead = LeadIn() if lead_in is None else lead_in
        self.data = mujoco.MjData(self.model)
        self.filter = SafetyFilter(limits)
        m = self.model
        hands = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, n) for n in HAND_JOINTS]
        # the hands' actuators, their own safety filter and qpos (None: a model without hand joints)
        self.hand_actuators = np.array(hands) if min(hands) >= 0 else None
        self.hand_filter = SafetyFilter(SafetyLimits.from_urdf(joints=HAND_JOINTS)) if min(hands) >= 0 else None
        self.hand_qpos = joint_qpos_addresses(m, HAND_JOINTS) if min(hands) >= 0 else None
        self.arm_qpos = joint_qpos_addresses(m, ARM_JOINTS)
        self._arm_columns = _columns(self.arm_qpos)
        self.arm_dofs = m.jnt_dofadr[[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n) for n in ARM_JOINTS]]
        self.arm_actuators = np.array([mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, n) for n in ARM_JOINTS])
        if np.any(self.arm_actuators < 0):
            raise PepperSimError(f"model: actuator {ARM_JOINTS[int(np.argmin(self.arm_actuators))]!r} not found")
        ctrl = m.actuator_ctrlrange[self.arm_actuators]
        self._ctrl_low, self._ctrl_high = ctrl.T.copy()[:, :, None]  # (10, 1): joints along the first axis
        lim = self.filter.limits
        if np.any(ctrl[:, 0] > lim.low + 1e-9) or np.any(ctrl[:, 1] < lim.high - 1e-9):
            raise PepperSimError("model: an arm actuator's ctrlrange is narrower than the safety limits")
        self.home_key = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, HOME_KEY)
        if self.home_key < 0:
            raise PepperSimError(f"model: keyframe {HOME_KEY!r} not found")
        def adr(name: str) -> int:
            return int(m.sensor_adr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SENSOR, name)])

        self._force_adr = _columns(np.array([adr(_FORCE_PREFIX + j) for j in ARM_JOINTS]))
        self._contact_adr = _columns(np.array([adr(_CONTACT_PREFIX + p) for p in self.contact_pairs], dtype=int))
        self._site_adr = np.array([adr(_SITE_PREFIX + site) + np.arange(3) for site in SITE_ORDER])
        self._site_ids = np.array([mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, site) for site in SITE_ORDER])
        # velocity feed-forward time kv / kp of each arm position servo (gainprm = kp, biasprm = (0, -kp, -kv))
        self.feedforward_s = -m.actuator_biasprm[self.arm_actuators, 2] / m.actuator_gainprm[self.arm_actuators, 0]
        self._feedforward = self.feedforward_s[:, None]
        self._qpos_slice = slice(mujoco.mj_stateSize(m, mujoco.mjtState.mjSTATE_TIME),
                                 mujoco.mj_stateSize(m, mujoco.mjtState.mjSTATE_TIME | mujoco.mjtState.mjSTATE_QPOS))
        self._state_spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
        self._state_size = mujoco.mj_stateSize(m, self._state_spec)
        self._scratch = mujoco.MjData(m)
        self._target = None
        self.renderers: dict[tuple[int, int], mujoco.Renderer] = {}  # offscreen renderers by size (sim.render)
        self.reset()
        self._home = (self._state(), self.data.ctrl.copy())  # where every replay starts

    @property
    def timestep(self) -> float:
        """Physics timestep (s)."""
        return float(self.model.opt.timestep)

    @property
    def home_rad(self) -> np.ndarray:
        """(10,) arm joints of the ``home`` keyframe."""
        return self.model.key_qpos[self.home_key][self.arm_qpos].copy()

    @property
    def joint_rad(self) -> np.ndarray:
        """(10,) current arm joint positions."""
        return self.data.qpos[self.arm_qpos].copy()

    @property
    def command_rad(self) -> np.ndarray:
        """(10,) current arm position commands (ctrl)."""
        return self.data.ctrl[self.arm_actuators].copy()

    def reset(self) -> None:
        """Put the robot at ``home`` at rest, every position actuator commanding its home position."""
        m, d = self.model, self.data
        mujoco.mj_resetDataKeyframe(m, d, self.home_key)
        for a in range(m.nu):
            if m.actuator_trntype[a] == mujoco.mjtTrn.mjTRN_JOINT:
                q = d.qpos[m.jnt_qposadr[m.actuator_trnid[a, 0]]]
                d.ctrl[a] = np.clip(q, *m.actuator_ctrlrange[a]) if m.actuator_ctrllimited[a] else q
        mujoco.mj_forward(m, d)
        self._target = self.command_rad

    def set_targets(self, targets: dict[str, float]) -> None:
        """Set the arm targets of the named joints (rad); others keep theirs. ``step`` moves towards them."""
        unknown = sorted(set(targets) - set(ARM_JOINTS))
        if unknown:
            raise PepperSimError(f"field 'targets': unknown arm joint {unknown[0]!r}")
        target = self._target.copy()
        for name, value in targets.items():
            target[ARM_JOINTS.index(name)] = value
        self.filter.check_finite(target[None])
        self._target = target

    def step(self, n: int = 1) -> ReplayResult:
        """Advance ``n`` physics steps towards the targets (through the safety layer)."""
        if not (isinstance(n, int) and n >= 1):
            raise PepperSimError(f"field 'n': must be a positive integer of steps, got {n!r}")
        return self.run(self._target[None], fps=1.0 / (n * self.timestep))

    def lead_in(self, first_rad: np.ndarray, start: np.ndarray | None = None) -> np.ndarray:
        """(L, 10) frames at ``lead.rate`` easing from ``start`` (default the current command) to ``first_rad``
        (clamped), around the body.

        The way goes through the poses of `pepper_sim.retarget.solve3d.clear_path` (straight in joint space where
        that is clear of the body and the other arm, else by a via pose with the upper arms raised forward); each
        leg a cosine ease (starts and stops at rest) of at least ``lead.min_s``, at ``lead.speed`` of each
        velocity limit on average at most, then ``lead.hold_s`` of holding (see ``LeadIn``).
        """
        lim, lead = self.filter.limits, self.lead
        start = self.command_rad if start is None else np.asarray(start, dtype=np.float64)
        goal = self.filter.clamp(np.asarray(first_rad)[None])[0][0]
        legs = []
        for pose in self.filter.clamp(clear_path(start, goal))[0]:
            move_s = max(lead.min_s, float(np.max(np.abs(pose - start) / (lead.speed * lim.velocity))))
            n_move = int(np.ceil(move_s * lead.rate))
            ease = 0.5 - 0.5 * np.cos(np.pi * np.arange(1, n_move + 1) / max(n_move, 1))
            legs.append(start + ease[:, None] * (pose - start))
            start = pose
        return np.vstack([*legs, np.repeat(goal[None], int(np.ceil(lead.hold_s * lead.rate)), axis=0)])

    def replay(self, targets_rad: np.ndarray, fps: float = FPS, lead_in: bool = True,
               hands: np.ndarray | None = None) -> ReplayResult:
        """Reset to ``home``, ease to frame 0 (``lead_in``), then execute the (T, 10) frame targets at ``fps``.

        Tracking errors and the frame arrays cover the T frames; forces and contacts of the lead-in
        count in the safety report too (it is part of executing the action). ``hands``: (T, 2) targets of
        `HAND_JOINTS` (`pepper_sim.robot.joints.hand_targets`) through their own safety filter; None holds them.
        """
        return self._execute(self._plan_replay(targets_rad, fps, lead_in, hands), self._home[0])

    def replay_many(self, trajectories: list[np.ndarray], fps: float = FPS, lead_in: bool = True,
                    threads: int | None = None, hands: list[np.ndarray | None] | None = None) -> list[ReplayResult]:
        """``replay`` each (T_i, 10) trajectory (with its ``hands`` entry), all in one multi-threaded
        ``mujoco.rollout`` call.

        Same numbers as one ``replay`` after another; the simulator is left reset at ``home``.
        """
        if not trajectories:
            raise PepperSimError("field 'trajectories': empty list")
        if hands is not None and len(hands) != len(trajectories):
            raise PepperSimError(f"field 'hands': {len(hands)} entries for {len(trajectories)} trajectories")
        plans = [self._plan_replay(t, fps, lead_in, None if hands is None else hands[i])
                 for i, t in enumerate(trajectories)]
        longest = max(len(p.ctrl) for p in plans)
        ctrl = np.stack([np.vstack([p.ctrl, np.repeat(p.ctrl[-1:], longest - len(p.ctrl), axis=0)]) for p in plans])
        start = self._home[0]
        n_threads = max(1, min(len(plans), threads or os.cpu_count() or 1))
        datas = [mujoco.MjData(self.model) for _ in range(n_threads)]
        state, sensors = self._rollout(datas, np.repeat(start[None], len(plans), axis=0), ctrl)
        results = [self._result(p, start, state[i, : len(p.ctrl)], sensors[i, : len(p.ctrl)])
                   for i, p in enumerate(plans)]
        self.reset()
        return results

    def run(self, targets_rad: np.ndarray, fps: float = FPS) -> ReplayResult:
        """Execute (T, 10) frame targets at ``fps`` from the current state; ``self.data`` ends at the last step."""
        _check_fps(fps)
        targets = self.filter.check_finite(targets_rad)
        plan = self._plan(targets, np.full(len(targets), 1.0 / fps), skip=0, fps=fps, ctrl0=self.data.ctrl.copy())
        return self._execute(plan, self._state())

    def _plan_replay(self, targets_rad: np.ndarray, fps: float, lead_in: bool,
                     hands: np.ndarray | None = None) -> _Plan:
        """The plan of ``replay``: from ``home`` (the lead-in starts at its command)."""
        _check_fps(fps)
        targets = self.filter.check_finite(targets_rad)
        home_ctrl = self._home[1]
        if not lead_in:
            plan = self._plan(targets, np.full(len(targets), 1.0 / fps), skip=0, fps=fps, ctrl0=home_ctrl)
        else:
            lead = self.lead_in(targets[0], start=home_ctrl[self.arm_actuators])
            dts = np.r_[np.full(len(lead), 1.0 / self.lead.rate), np.full(len(targets), 1.0 / fps)]
            plan = self._plan(np.vstack([lead, targets]), dts, skip=len(lead), fps=fps, ctrl0=home_ctrl)
        return plan if hands is None else self._drive_hands(plan, hands, len(targets))

    def _drive_hands(self, plan: _Plan, hands: np.ndarray, frames: int) -> _Plan:
        """``plan`` with its hand controls following the (frames, 2) ``hands`` targets (the lead-in moves them
        to the first one), filtered by the hands' safety filter and interpolated linearly between frames."""
        if self.hand_filter is None:
            raise PepperSimError("field 'hands': the model has no LHand / RHand actuators")
        targets = self.hand_filter.check_finite(hands)
        if len(targets) != frames:
            raise PepperSimError(f"field 'hands': {len(targets)} frames for {frames} arm frames")
        values = np.vstack([np.repeat(targets[:1], plan.skip, axis=0), targets])
        start = self._home[1][self.hand_actuators]
        commanded = self.hand_filter.filter(values, start=start, dt=np.diff(plan.knots)).commanded
        t = np.minimum(self.timestep * np.arange(1, len(plan.ctrl) + 1), plan.knots[-1])
        for k, actuator in enumerate(self.hand_actuators):
            plan.ctrl[:, actuator] = np.interp(t, plan.knots, np.r_[start[k], commanded[:, k]])
        return replace(plan, hands=commanded[plan.skip:], hand_clamped=self.hand_filter.clamp(targets)[1])

    def _plan(self, targets: np.ndarray, dts: np.ndarray, skip: int, fps: float, ctrl0: np.ndarray) -> _Plan:
        """Filter frames ``targets`` (each ``dts`` after the previous) from the command ``ctrl0`` (nu,), and
        turn them into per-step controls: the linear reference plus velocity feed-forward, in ctrlrange."""
        h, arm = self.timestep, self.arm_actuators
        start = ctrl0[arm]
        cmd = self.filter.filter(targets, start=start, dt=dts)
        knots = np.concatenate([[0.0], np.cumsum(dts)])
        n_steps = max(1, round(knots[-1] / h))
        t = np.minimum(h * np.arange(1, n_steps + 1), knots[-1])
        segment = clip(np.searchsorted(knots, t, side="left") - 1, 0, len(dts) - 1)  # t in (knot k, knot k+1]
        # joints along the first axis, steps along the second: long rows for numpy
        values = np.concatenate([start[:, None], cmd.commanded.T], axis=1)
        slope = np.subtract(values[:, 1:], values[:, :-1]) / dts
        slope_at = slope[:, segment]
        reference = values[:, segment] + (t - knots[segment]) * slope_at
        ctrl = np.empty((n_steps, len(ctrl0)))
        ctrl[:] = ctrl0
        ctrl[:, arm] = clip(reference + self._feedforward * slope_at, self._ctrl_low, self._ctrl_high).T
        return _Plan(cmd=cmd, knots=knots, ctrl=ctrl, skip=skip, fps=float(fps))

    def _state(self) -> np.ndarray:
        state = np.empty(self._state_size)
        mujoco.mj_getState(self.model, self.data, state, self._state_spec)
        return state

    def _rollout(self, datas: list[mujoco.MjData], start: np.ndarray,
                 ctrl: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        # inputs made here in the layout the C call takes: no per-call shape checks or input copies
        n, steps = ctrl.shape[:2]
        state, sensors = np.empty((n, steps, self._state_size)), np.empty((n, steps, self.model.nsensordata))
        rollout.rollout([self.model] * n, datas, np.ascontiguousarray(start), np.ascontiguousarray(ctrl),
                        skip_checks=True, nstep=steps, state=state, sensordata=sensors)
        warnings = sum(d.warning.number for d in datas)
        if np.any(warnings) or not np.isfinite(state).all():
            raise SimulationError(f"physics unstable during replay (MuJoCo warnings {warnings})")
        return state, sensors

    def _execute(self, plan: _Plan, start: np.ndarray) -> ReplayResult:
        """Run one plan from the state ``start``; ``self.data`` ends at its last step."""
        m, d = self.model, self.data
        state, sensors = self._rollout([self._scratch], start[None], plan.ctrl[None])
        mujoco.mj_setState(m, d, state[0, -1], self._state_spec)
        d.ctrl[:] = plan.ctrl[-1]
        mujoco.mj_forward(m, d)
        self._target = plan.cmd.commanded[-1].copy()
        return self._result(plan, start, state[0], sensors[0])

    def _result(self, plan: _Plan, start: np.ndarray, state: np.ndarray, sensors: np.ndarray) -> ReplayResult:
        """Frame arrays, tracking errors and the safety report of an executed plan (lead-in left out)."""
        h = self.timestep
        qpos = np.concatenate([start[None, self._qpos_slice], state[:, self._qpos_slice]])
        arm_qpos = qpos[:, self._arm_columns]
        at_frame = np.minimum(np.rint(plan.knots[1 + plan.skip:] / h).astype(int), len(state))
        commanded = plan.cmd.commanded[plan.skip:]
        measured = arm_qpos[at_frame]
        error = np.degrees(commanded - measured)
        sites = self._sites(qpos[-1], sensors, at_frame)
        columns = sites_to_planar(sites)
        return ReplayResult(
            fps=plan.fps, commanded_rad=commanded, measured_rad=measured, planar_deg=columns[:, :4],
            arm_up=columns[:, 4:6] > 50, frontal_deg=sites_to_planar(sites, "frontal")[:, :4],
            hand_open=None if plan.hands is None else qpos[at_frame][:, self.hand_qpos] > 0.5,
            hand_commanded=plan.hands,
            tracking_rms_deg=np.sqrt(np.add.reduce(error**2, axis=0) / len(error)),
            tracking_max_deg=np.maximum(error.max(axis=0), -error.min(axis=0)),
            safety=self._report(plan, sensors, arm_qpos),
            qpos=qpos, step_dt=h, lead_in_s=float(plan.knots[plan.skip]),
        )

    def _sites(self, last_qpos: np.ndarray, sensors: np.ndarray, rows: np.ndarray) -> np.ndarray:
        """(R, 6, 3) arm sites at the ``qpos`` rows ``rows`` (0..S): a step's sensors see the state it starts
        from, so row r < S is sensor reading r, row S the forward kinematics of the last state."""
        sites = sensors[np.minimum(rows, len(sensors) - 1)[:, None, None], self._site_adr]
        last = rows == len(sensors)
        if last.any():
            self._scratch.qpos[:] = last_qpos
            mujoco.mj_kinematics(self.model, self._scratch)
            sites[last] = self._scratch.site_xpos[self._site_ids]
        return sites

    def _report(self, plan: _Plan, sensors: np.ndarray, arm_qpos: np.ndarray) -> SafetyReport:
        """Safety report; contacts are counted in 1/fps bins of the executed time (lead-in included), the range
        overshoot over every physics step; the hands' clamped frames beside the arm joints' where they were driven."""
        cmd, fps = plan.cmd, plan.fps
        names, limits = self.filter.limits.joints, self.filter.limits
        # the extremes first: the overshoot of the lowest and the highest position is the largest one
        beyond = np.maximum(np.maximum(limits.lower - arm_qpos.min(axis=0), arm_qpos.max(axis=0) - limits.upper), 0.0)
        # |force| / effort is largest where |force| is (per joint: the same effort)
        force = sensors[:, self._force_adr]
        force_ratio = float((np.maximum(force.max(axis=0), -force.min(axis=0)) / limits.effort).max())
        contact = sensors[:, self._contact_adr] > 0
        self_collisions, pairs = 0, {}
        if contact.any():
            rows = np.flatnonzero(contact.any(axis=1))  # few: the bins are filled from those steps only
            bins = np.ceil(self.timestep * np.arange(1, len(sensors) + 1) * fps - 1e-6).astype(int) - 1
            touching = np.zeros((bins[-1] + 1, len(self.contact_pairs)), dtype=bool)
            np.logical_or.at(touching, bins[rows], contact[rows])
            self_collisions = int(touching.any(axis=1).sum())
            pairs = {p: c for p, c in zip(self.contact_pairs, touching.sum(axis=0).tolist(), strict=True) if c}
        return SafetyReport(
            clamped_frames=dict(zip(names, cmd.clamped_frames.tolist(), strict=True))
            | ({} if plan.hand_clamped is None else dict(zip(HAND_JOINTS, plan.hand_clamped.tolist(), strict=True))),
            velocity_limited_frames=dict(zip(names, cmd.velocity_limited_frames.tolist(), strict=True)),
            peak_velocity_ratio=cmd.peak_velocity_ratio,
            peak_force_ratio=force_ratio,
            self_collisions=self_collisions,
            collision_pairs=pairs,
            max_clamp_deg=float(np.degrees(cmd.max_clamp)),
            range_overshoot_deg=dict(zip(names, np.degrees(beyond).tolist(), strict=True)),
        )

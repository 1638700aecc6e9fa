"""3D retargeting: joint trajectories whose frontal-plane picture shows the requested planar angles.

**The picture.** Per arm the data gives the shoulder angle ``a`` (degrees from vertical, outward
positive), the unsigned elbow bend ``b`` and whether the wrist is above the elbow. Both angles are
unsigned image angles, so one picture is one of four 2D arms: with the upper arm's image direction
``alpha = su * (90 - a)`` (measured from outward horizontal, up positive; ``su`` = elbow above or
below the shoulder) and the forearm's ``beta = alpha + sb * b`` (``sb`` = which way it folds), the
wrist is above the elbow exactly when ``sin(beta) > 0``. Everything is solved for the left arm
(x forward, y outward, z up); the right arm is its mirror image (y -> -y keeps ShoulderPitch and
flips ShoulderRoll, ElbowYaw, ElbowRoll).

**The family.** A 3D direction that projects to the image direction ``alpha`` is
``(sin phi, cos phi cos alpha, cos phi sin alpha)`` for a lean ``phi`` towards the viewer (+x).
The upper arm (the shoulder -> elbow site vector ``o`` = (0.1812, 0.015, 0.00013) m rotated by
``Ry(pitch) Rz(roll)``) takes the lean ``phi``, the forearm the lean ``chi``; with both leans each
2D arm has a closed-form joint solution:

- roll: the y component of ``Rz(roll) o`` is ``L sin(roll + delta)`` (``L``, ``delta`` the length and
  angle of o's x-y part), so ``roll = asin(|o| e_y / L) - delta``;
- pitch: ``Ry(pitch)`` turns the x-z part ``(L cos(roll + delta), o_z)`` onto ``|o| (e_x, e_z)``, so
  ``pitch = atan2(o_z, L cos(roll + delta)) - atan2(e_z, e_x)``;
- elbow: in the elbow frame (``Ry(pitch) Rz(roll) Ry(-0.157)``, the fixed tilt of the URDF) the forearm
  direction ``g`` equals ``Rx(yaw) (cos er, sin er, 0)``, so ``ElbowRoll = -acos(g_x)`` (left arm) and
  ``ElbowYaw = atan2(-g_z, -g_y)``; WristYaw stays 0.

The planar method is close to the member ``phi = 0`` (its forearm leans by the elbow tilt). Leaning
shows what the frontal plane cannot: with ``u`` and ``f`` the upper arm and forearm, the 3D bend obeys
``cos(u, f) = sin(phi) sin(chi) + cos(phi) cos(chi) cos(b)``, so an image bend ``b`` near 180 deg needs
only ``tan(phi) tan(chi) >= 1`` (a forearm pointing at the viewer folds back in the image), within
ElbowRoll's 89.5 deg; and the upper arm below the shoulder with the forearm up is just another 2D arm.

**The frontal representation** (`pepper_sim.files.pose_angles`: the shoulder ``a`` over the full circle from
hanging, the bend ``b`` signed by the forearm's side) names one 2D arm: ``alpha = a - 90`` and ``beta = alpha + b``,
so there is one candidate branch and no flag (two, ``alpha + b`` and ``alpha``, where the arm is nearly straight,
``|b|`` below `STRAIGHT_DEG`: its side is noise, and the straight arm, at the cost of its picture error, spares a
twist of the elbow: its ElbowYaw is free); the arm raised overhead (``a`` near 180) is ``alpha`` near 90, which the
closed form reaches with ShoulderPitch near -90 deg (Pepper raises its arm forward and up), inside the pitch range.
Picture errors are then those of the frontal angles (wrapped). Frontal pictures (the gesture library's) are also
scored by the body: every lean candidate's clearance is computed before the best are kept (a candidate touching
costs ``W_COLLISION``, one nearer than ``NEAR_M`` up to ``W_NEAR``: the servos lag between frames), a clipped
candidate costs ``W_NEAR`` more than an exact one, and the best of every upper-arm lean is kept beside the ``KEEP``
cheapest, so forearms folded across the body are shown in front of it and a raise overhead can lean forward; too
fast steps are shortened for the arm as a whole. The dataset's pictures (the ICDL data) are solved as before.

**Choosing one member per frame.** Candidates are the 2D arms the flag allows (one per fold side; all
four without flags) times a grid of leans (``PHI_DEG`` x ``CHI_DEG``). Each is clipped into the joint
ranges less ``MARGIN_RAD`` (so nothing is clamped later) and scored by how far it had to be clipped
(0 inside the reach; where no candidate of a frame is exact, by its actual picture error and flag, so
the nearest picture wins) and a small preference for the frontal plane; the ``KEEP`` best per 2D arm
and frame go into a Viterbi pass whose transition cost is the squared joint step in units of the
velocity limit, plus a steep penalty above ``VELOCITY_FRACTION`` of it: one continuous solution, no
branch flips the motors could not follow. The chosen path is checked for self-collision, conservatively:
spheres covering the arm's collision geoms of the MuJoCo model against capsules containing the torso,
hip, pelvis, neck and head geoms, and against the other arm, with ``CLEARANCE_M`` to spare. Touching
candidates are penalised and the pass repeated; where every candidate of a picture touches, the arm
holds its last clear pose (frontal: shows the nearest clear picture). `clear_path` plans the simulator's lead-in
around the body with the same spheres. Steps the picture asks faster than the motors can follow are shortened to
``VELOCITY_FRACTION`` of the limit. ``Solution`` reports the picture error per frame and which frames
were out of reach, shortened or held. All of it is numpy over arms x frames x candidates; the model
geometry is read once per process.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property, lru_cache
from itertools import pairwise

import mujoco
import numpy as np

from pepper_sim.errors import PepperSimError
from pepper_sim.files.pose_angles import STRAIGHT_DEG
from pepper_sim.robot.joints import ARM_JOINTS, SAFETY_MARGIN_RAD, home_vector, limit_arrays, robot_path

PHI_DEG = (-15.0, 0.0, 15.0, 30.0, 45.0, 60.0)  # upper-arm leans towards the viewer
CHI_DEG = (-15.0, 0.0, 15.0, 30.0, 45.0, 60.0, 75.0)  # forearm leans
KEEP = 6  # candidates per 2D arm and frame that enter the Viterbi pass
MARGIN_RAD = 2 * SAFETY_MARGIN_RAD  # kept clear of every joint limit, so the safety layer clamps nothing
CLEARANCE_M = 0.01  # distance kept between the arm's collision geoms and the body's
# closer than NEAR_M to the body costs up to W_NEAR: a frame barely clear leaves no room for the servos' lag between
# frames (the heavy shoulder lags the elbow)
NEAR_M, W_NEAR = 0.04, 100.0
VELOCITY_FRACTION = 0.6  # planned steps stay below this share of each velocity limit: the servos lag
# near full speed (the passive damping eats the effort), so faster plans are not tracked within 3 deg
W_PICTURE, W_FLAG, W_COLLISION, W_LEAN = 20.0, 200.0, 500.0, 1.0  # costs per deg, mismatch, contact, rad^2
W_STEP, W_FAST = 2.0, 2000.0  # per (step / limit)^2 and per unit of step / limit above VELOCITY_FRACTION
SIDES = ("L", "R")
SOLVED = ("ShoulderPitch", "ShoulderRoll", "ElbowYaw", "ElbowRoll")  # per arm; WristYaw stays 0
HANGING = home_vector(tuple(f"L{name}" for name in SOLVED))  # the left arm at home, hanging beside the body
ARM_COLUMNS = np.array([ARM_JOINTS.index(side + name) for side in SIDES for name in SOLVED])  # into ARM_JOINTS
MIRROR = np.array([[1.0, 1.0, 1.0, 1.0], [1.0, -1.0, -1.0, -1.0]])  # left, right: y -> -y flips all but pitch


@dataclass(frozen=True)
class ArmGeometry:
    """The left arm's kinematics and collision spheres, and the body's capsules (world frame)."""

    shoulder: np.ndarray  # (3,) world position of the shoulder joint
    elbow_offset: np.ndarray  # (3,) elbow origin in the bicep frame
    tilt: np.ndarray  # (3, 3) fixed rotation of the elbow frame
    wrist_offset: np.ndarray  # (3,) wrist origin in the forearm frame
    upper_spheres: np.ndarray  # (U, 4) centre in the bicep frame, radius
    fore_spheres: np.ndarray  # (F, 4) centre in the forearm frame (WristYaw 0), radius
    body_a: np.ndarray  # (Q, 3) capsule segment starts (world)
    body_ab: np.ndarray  # (Q, 3) segment vectors (end - start)
    body_r: np.ndarray  # (Q,) radii
    low: np.ndarray  # (4,) ShoulderPitch, ShoulderRoll, ElbowYaw, ElbowRoll lower limits (left arm, with margin)
    high: np.ndarray  # (4,) upper limits
    velocity: np.ndarray  # (4,) rad/s

    # Constants derived once (the retargeting runs often on short sequences: numpy calls dominate its time).
    @cached_property
    def upper_arm(self) -> tuple[float, float, float]:
        """Length and angle of the elbow offset's x-y part, and its full length (``solve_upper``)."""
        o = self.elbow_offset
        return np.hypot(o[0], o[1]), np.arctan2(o[1], o[0]), np.linalg.norm(o)

    @cached_property
    def yaw_tilt(self) -> np.ndarray:
        """(3, 3) the elbow tilt with columns y, z negated: ElbowYaw is the angle of (-g_y, -g_z)."""
        return self.tilt * np.array([1.0, -1.0, -1.0])

    @cached_property
    def joint_bounds(self) -> tuple[np.ndarray, ...]:
        """Lower and upper limits of (pitch, roll) shaped (2, 1, 1, 1, 1), then of (yaw, elbow) (2, 1, 1, 1, 1, 1):
        to clip ``solve_upper``'s and ``solve_forearm``'s stacked outputs."""
        upper, fore = (2, 1, 1, 1, 1), (2, 1, 1, 1, 1, 1)
        return (self.low[:2].reshape(upper), self.high[:2].reshape(upper), self.low[2:].reshape(fore),
                self.high[2:].reshape(fore))

    @cached_property
    def body_terms(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """|ab|^2, the same kept away from 0, a.ab and |a|^2 of the body's capsules (``body_gap``)."""
        a, ab = self.body_a, self.body_ab
        length2 = (ab * ab).sum(1)
        return length2, np.maximum(length2, 1e-12), (a * ab).sum(1), (a * a).sum(1)

    @cached_property
    def body_matrix(self) -> np.ndarray:
        """(2 Q, 3) the capsules' segment vectors ab, then their starts a (``body_gap``)."""
        return np.concatenate([self.body_ab, self.body_a])

    @cached_property
    def forearm_bound(self) -> tuple[np.ndarray, float]:
        """Centre (forearm frame) and radius of one sphere holding every forearm sphere (``_forearm_gap``)."""
        centre = self.fore_spheres[:, :3].mean(axis=0)
        reach = np.linalg.norm(self.fore_spheres[:, :3] - centre, axis=1) + self.fore_spheres[:, 3]
        return centre, float(reach.max())

    @cached_property
    def sphere_radii(self) -> np.ndarray:
        """(S,) radii of the upper-arm spheres, then the forearm's."""
        return np.concatenate([self.upper_spheres[:, 3], self.fore_spheres[:, 3]])


def _rotation(quat: np.ndarray) -> np.ndarray:
    out = np.zeros(9)
    mujoco.mju_quat2Mat(out, quat)
    return out.reshape(3, 3)


def _geom_segment(model: mujoco.MjModel, g: int, frame_pos: np.ndarray,
                  frame_rot: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """A capsule (start, end, radius) in the given frame that contains geom ``g`` (sphere, capsule, cylinder, box)."""
    size = model.geom_size[g]
    rot = frame_rot @ _rotation(model.geom_quat[g])
    centre = frame_pos + frame_rot @ model.geom_pos[g]
    kind = int(model.geom_type[g])
    if kind == int(mujoco.mjtGeom.mjGEOM_SPHERE):
        return centre, centre, float(size[0])
    if kind in (int(mujoco.mjtGeom.mjGEOM_CAPSULE), int(mujoco.mjtGeom.mjGEOM_CYLINDER)):  # capsule holds cylinder
        axis = rot[:, 2] * size[1]
        return centre - axis, centre + axis, float(size[0])
    if kind == int(mujoco.mjtGeom.mjGEOM_BOX):
        k = int(np.argmax(size))
        axis = rot[:, k] * size[k]
        return centre - axis, centre + axis, float(np.linalg.norm(np.delete(size, k)))
    raise PepperSimError(f"model: geom {g} has a type the collision check does not cover ({kind})")


def _spheres(a: np.ndarray, b: np.ndarray, r: float) -> np.ndarray:
    """(n, 4) spheres whose union contains the capsule a-b of radius r."""
    length = float(np.linalg.norm(b - a))
    n = max(1, int(np.ceil(length / r)))
    step = length / n
    t = (np.arange(n) + 0.5) / n if length > 0 else np.zeros(1)
    centres = a[None] + t[:, None] * (b - a)[None]
    radius = np.hypot(r, 0.5 * step)
    return np.column_stack([centres, np.full(n, radius)])


def _body_id(model: mujoco.MjModel, name: str) -> int:
    i = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)
    if i < 0:
        raise PepperSimError(f"model: body {name!r} not found")
    return i


@lru_cache(maxsize=1)
def arm_geometry() -> ArmGeometry:
    """Read the left arm's chain and collision geoms, and the body's, from the robot model (once per process)."""
    model = mujoco.MjModel.from_xml_path(str(robot_path()))
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    shoulder, bicep, elbow, forearm, wrist, hand = (_body_id(model, n) for n in
                                                    ("LShoulder", "LBicep", "LElbow", "LForeArm", "l_wrist", "l_hand"))
    tilt = _rotation(model.body_quat[elbow])
    wrist_offset = model.body_pos[wrist].copy()
    frames = {  # body -> (frame: 0 bicep, 1 forearm; position and rotation in that frame), WristYaw 0
        bicep: (0, np.zeros(3), np.eye(3)),
        elbow: (1, np.zeros(3), np.eye(3)),  # a sphere at the elbow origin: the tilt does not matter
        forearm: (1, np.zeros(3), np.eye(3)),
        wrist: (1, wrist_offset, np.eye(3)),
        hand: (1, wrist_offset + model.body_pos[hand], _rotation(model.body_quat[hand])),
    }
    colliding = (model.geom_contype != 0) | (model.geom_conaffinity != 0)
    parts: tuple[list, list] = ([], [])
    for body, (frame, pos, rot) in frames.items():
        for g in np.flatnonzero(colliding & (model.geom_bodyid == body)):
            parts[frame].append(_spheres(*_geom_segment(model, int(g), pos, rot)))
    arm_bodies = set()
    for side in SIDES:
        root = _body_id(model, f"{side}Shoulder")
        arm_bodies |= {b for b in range(model.nbody) if _ancestor(model, b, root)}
    body = []
    for g in np.flatnonzero(colliding):
        b = int(model.geom_bodyid[g])
        if b in arm_bodies or b == 0:
            continue
        body.append(_geom_segment(model, int(g), data.xpos[b], data.xmat[b].reshape(3, 3)))
    lim = limit_arrays(tuple(f"L{name}" for name in SOLVED))
    return ArmGeometry(
        shoulder=data.xpos[shoulder].copy(), elbow_offset=model.body_pos[elbow].copy(), tilt=tilt,
        wrist_offset=wrist_offset, upper_spheres=np.vstack(parts[0]), fore_spheres=np.vstack(parts[1]),
        body_a=np.array([s[0] for s in body]), body_ab=np.array([s[1] - s[0] for s in body]),
        body_r=np.array([s[2] for s in body]), low=lim["lower"] + MARGIN_RAD, high=lim["upper"] - MARGIN_RAD,
        velocity=lim["velocity"],
    )


def _ancestor(model: mujoco.MjModel, body: int, root: int) -> bool:
    while body > 0:
        if body == root:
            return True
        body = int(model.body_parentid[body])
    return False


def solve_upper(upper: tuple, geo: ArmGeometry) -> np.ndarray:
    """Closed form: the upper arm's unit direction (x, y, z arrays; the elbow site's) -> (2, ...) ShoulderPitch,
    ShoulderRoll."""
    length, delta, norm = geo.upper_arm
    out = np.empty((2, *np.shape(upper[1])))
    pitch, roll = out
    np.arcsin(np.clip(norm * upper[1] / length, -1.0, 1.0), out=roll)
    roll -= delta
    np.subtract(np.arctan2(geo.elbow_offset[2], length * np.cos(roll + delta)), np.arctan2(upper[2], upper[0]),
                out=pitch)
    # wrap into [-pi, pi): the numbers of (pitch + pi) % (2 pi) - pi for pitch in (-2 pi, 2 pi), without np.mod's
    # float division (the subtraction is exact there, the addition rounds as np.mod's does)
    pitch += np.pi
    np.subtract(pitch, 2 * np.pi, out=pitch, where=pitch >= 2 * np.pi)
    np.add(pitch, 2 * np.pi, out=pitch, where=pitch < 0.0)
    pitch -= np.pi
    return out


def solve_forearm(pitch: np.ndarray, roll: np.ndarray, beta: np.ndarray, geo: ArmGeometry) -> np.ndarray:
    """Closed form: ShoulderPitch, ShoulderRoll (...) and the forearm's image direction ``beta`` (broadcast) ->
    (2, C, ...) ElbowYaw, ElbowRoll (left arm) for every forearm lean chi of ``CHI_DEG``.

    The forearm direction ``f = sin(chi) e_x + cos(chi) h`` with ``h = (0, cos beta, sin beta)`` is linear in
    (sin chi, cos chi), so its elbow-frame image ``g = tilt^T Rz(roll)^T Ry(pitch)^T f`` is two small matrix
    products: per (pitch, roll) the images of ``e_x`` and ``h``, then one product with the lean table.
    """
    cp, sp, cr, sr = np.cos(pitch), np.sin(pitch), np.cos(roll), np.sin(roll)
    cb, sb = np.cos(beta), np.sin(beta)
    shape = np.broadcast_shapes(cp.shape, cb.shape)
    w = np.empty((6, *shape))  # Rz^T Ry^T e_x = (cr cp, -sr cp, sp), then Rz^T Ry^T h
    np.multiply(cr, cp, out=w[0])
    np.multiply(-sr, cp, out=w[1])
    w[2] = sp
    np.subtract(cb * sr, sb * cr * sp, out=w[3])
    np.add(cb * cr, sb * sr * sp, out=w[4])
    np.multiply(sb, cp, out=w[5])
    rows = _leans()[3]
    # plain 2D products (one BLAS call each, the candidates along the long last axis) instead of many tiny ones
    tilted = geo.yaw_tilt.T @ w.reshape(2, 3, -1)  # (2, 3, n): both images in the elbow frame
    g = (rows.T @ tilted.reshape(2, -1)).reshape(rows.shape[1], 3, -1)  # (C, 3, n): g_x, -g_y, -g_z
    out = np.empty((2, rows.shape[1], *shape))
    np.arctan2(g[:, 2], g[:, 1], out=out[0].reshape(rows.shape[1], -1))
    np.arccos(np.clip(g[:, 0], -1.0, 1.0), out=out[1].reshape(rows.shape[1], -1))
    np.negative(out[1], out=out[1])
    return out


def left_frame(joints: np.ndarray) -> np.ndarray:
    """(T, 10) joints over ARM_JOINTS -> (2, T, 4) both arms' solved joints in the left arm's frame."""
    return joints[:, ARM_COLUMNS].reshape(-1, 2, 4).transpose(1, 0, 2) * MIRROR[:, None]


def arm_frames(q: np.ndarray, geo: ArmGeometry) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(..., 4) left-arm joints -> bicep rotation (..., 3, 3), elbow position (..., 3), forearm rotation (world)."""
    cp, sp, cr, sr = np.cos(q[..., 0]), np.sin(q[..., 0]), np.cos(q[..., 1]), np.sin(q[..., 1])
    cy, sy, ce, se = np.cos(q[..., 2]), np.sin(q[..., 2]), np.cos(q[..., 3]), np.sin(q[..., 3])
    zero = np.zeros_like(cp)
    shape = (*q.shape[:-1], 3, 3)
    bicep = np.stack([cp * cr, -cp * sr, sp, sr, cr, zero, -sp * cr, sp * sr, cp], -1).reshape(shape)  # Ry Rz
    elbow = np.stack([ce, -se, zero, cy * se, cy * ce, -sy, sy * se, sy * ce, cy], -1).reshape(shape)  # Rx Rz
    rows = bicep.reshape(-1, 3)  # products with fixed vectors as one 2D product each, not many tiny batched ones
    fore = (rows @ geo.tilt).reshape(shape) @ elbow
    return bicep, geo.shoulder + (rows @ geo.elbow_offset).reshape(shape[:-1]), fore


def arm_picture(q: np.ndarray, geo: ArmGeometry) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(..., 4) left-arm joints -> shoulder angle a, bend b (deg) and wrist above elbow, as the camera sees them."""
    _, elbow, fore = arm_frames(q, geo)
    e = elbow - geo.shoulder
    f = fore @ geo.wrist_offset
    shoulder = 90.0 - np.degrees(np.arctan2(np.abs(e[..., 2]), e[..., 1]))
    cross = e[..., 1] * f[..., 2] - e[..., 2] * f[..., 1]
    dot = e[..., 1] * f[..., 1] + e[..., 2] * f[..., 2]
    return shoulder, np.degrees(np.abs(np.arctan2(cross, dot))), f[..., 2] >= 0.0


def arm_picture_frontal(q: np.ndarray, geo: ArmGeometry) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(..., 4) left-arm joints -> full-circle shoulder angle, signed bend (deg) and wrist above elbow, as the
    camera sees them (the frontal representation)."""
    _, elbow, fore = arm_frames(q, geo)
    e = elbow - geo.shoulder
    f = fore @ geo.wrist_offset
    shoulder = np.degrees(np.arctan2(e[..., 1], -e[..., 2]))
    bend = np.degrees(np.arctan2(f[..., 1], -f[..., 2])) - shoulder
    return shoulder, 180.0 - np.mod(180.0 - bend, 360.0), f[..., 2] >= 0.0


def plain_error(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """|a - b| (the dataset's angles never wrap)."""
    return np.abs(a - b)


def wrapped_error(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """|a - b| of angles in degrees, the short way round the circle."""
    return np.abs(180.0 - np.mod(180.0 - (a - b), 360.0))


def arm_spheres(q: np.ndarray, geo: ArmGeometry) -> np.ndarray:
    """(..., 4) left-arm joints -> (..., S, 4) world centres and radii of the spheres covering the arm."""
    bicep, elbow, fore = arm_frames(q, geo)
    n_upper, lead = len(geo.upper_spheres), q.shape[:-1]
    out = np.empty((*lead, 4, len(geo.sphere_radii)))  # coordinate-major: the gaps run along the spheres
    up = (bicep.reshape(-1, 3) @ geo.upper_spheres[:, :3].T).reshape((*lead, 3, -1))
    np.add(geo.shoulder[:, None], up, out=out[..., :3, :n_upper])
    lo = (fore.reshape(-1, 3) @ geo.fore_spheres[:, :3].T).reshape((*lead, 3, -1))
    np.add(elbow[..., :, None], lo, out=out[..., :3, n_upper:])
    out[..., 3, :] = geo.sphere_radii
    return np.swapaxes(out, -1, -2)


def body_gap(spheres: np.ndarray, geo: ArmGeometry) -> np.ndarray:
    """(..., S, 4) spheres -> (...,) smallest gap (m) between any of them and the body's capsules.

    Point to segment a + t ab, expanded into dot products (one matrix product instead of per-coordinate work):
    |p - a - t ab|^2 = |p|^2 - 2 p.a + |a|^2 - 2 t s + t^2 |ab|^2 with s = p.ab - a.ab, t = clip(s / |ab|^2).
    Capsules run along the first axis of every array, spheres along the second: per-capsule numbers broadcast
    over long rows (numpy is slow over a short broadcast last axis).
    """
    length2, safe_length2, a_ab, a2 = geo.body_terms
    n_body = len(length2)
    p = np.moveaxis(spheres[..., :3], -1, 0).reshape(3, -1)  # (3, N) sphere centres
    products = geo.body_matrix @ p  # (2 Q, N): p.ab, then p.a
    s = products[:n_body]
    s -= a_ab[:, None]
    t = s / safe_length2[:, None]
    np.minimum(np.maximum(t, 0.0, out=t), 1.0, out=t)
    x, y, z = p
    dist2 = x * x
    dist2 += y * y
    dist2 += z * z  # |p|^2, the same sum as over the last axis
    dist2 = np.subtract(dist2, 2.0 * products[n_body:])
    dist2 += a2[:, None]
    dist2 -= 2.0 * t * s
    t *= t
    t *= length2[:, None]
    dist2 += t
    gap = np.sqrt(np.maximum(dist2, 0.0, out=dist2), out=dist2)
    gap -= geo.body_r[:, None]
    gap -= spheres[..., 3].reshape(-1)
    return gap.min(axis=0).reshape(spheres.shape[:-1]).min(axis=-1)


def arms_gap(left: np.ndarray, right: np.ndarray) -> np.ndarray:
    """(..., S, 4) spheres of the left arm and of the right arm solved in the left frame -> (...,) gap (m).

    Either argument may be a mirrored arm: the gap is the same.
    """
    mirrored = right * np.array([1.0, -1.0, 1.0, 1.0])
    d = np.linalg.norm(left[..., :, None, :3] - mirrored[..., None, :, :3], axis=-1)
    return (d - left[..., :, None, 3] - mirrored[..., None, :, 3]).min(axis=(-1, -2))


@lru_cache(maxsize=1)
def _leans() -> tuple[np.ndarray, ...]:
    """sin and cos of the upper-arm leans phi (P, 1, 1, 1) (outermost: they broadcast over long rows), the lean
    cost W_LEAN (phi^2 + chi^2) (P, C), and (2, C) the rows sin chi, cos chi of the forearm leans."""
    phi, chi = np.radians(PHI_DEG), np.radians(CHI_DEG)
    column = (-1, 1, 1, 1)
    return (np.sin(phi).reshape(column), np.cos(phi).reshape(column), W_LEAN * (phi[:, None] ** 2 + chi[None] ** 2),
            np.stack([np.sin(chi), np.cos(chi)]))


@dataclass(frozen=True)
class Solution:
    """What ``retarget_3d`` made of one sequence (the picture errors are computed when asked for)."""

    joints: np.ndarray  # (T, 10) rad over ARM_JOINTS
    out_of_reach: np.ndarray  # (T, 2) bool, no joint configuration within the limits shows the picture
    velocity_shortened: np.ndarray  # (T, 2) bool, the picture changed faster than the arm could follow
    held: np.ndarray  # (T, 2) bool, every configuration showing the picture touches: the arm held its last clear pose
    # or showed the nearest clear picture
    requested: np.ndarray  # (2, 2, T) per arm the outward shoulder angle and the bend asked for (deg)
    frontal: bool = False  # the request was in the frontal representation (full-circle shoulder, signed bend)

    @property
    def picture_error_deg(self) -> np.ndarray:
        """(T, 4) |requested - shown| planar degrees (frontal: wrapped)."""
        picture, error = (arm_picture_frontal, wrapped_error) if self.frontal else (arm_picture, plain_error)
        shoulder, bend, _ = picture(left_frame(self.joints), arm_geometry())
        err = np.empty((self.joints.shape[0], 4))
        err[:, [0, 2]] = error(shoulder, self.requested[:, 0]).T
        err[:, [1, 3]] = error(bend, self.requested[:, 1]).T
        return err


FOLDS = np.array([1.0, -1.0])  # which way the forearm folds in the image
FREE_FOLDS, FREE_SIDES = np.repeat(FOLDS, 2), np.tile(FOLDS, 2)  # without flags: both elbow sides of each fold


def _branches(a: np.ndarray, b: np.ndarray, flags: np.ndarray | None,
              frontal: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """(2, T) targets -> image angles alpha, beta (2, T, B) of the 2D arms: both fold sides, each with the
    elbow side the flag asks for (B = 2; the two elbow sides of a fold are mirror images: sin(beta) changes
    sign), or with both elbow sides without flags (B = 4); frontal targets name one 2D arm (B = 2: the second
    one straight where the bend is below STRAIGHT_DEG, else the same)."""
    if frontal:  # a (nearly) straight arm may be shown straight: no twist for a noisy sign
        alpha = np.radians(a - 90.0)[..., None]
        free = np.abs(b) < STRAIGHT_DEG
        return np.repeat(alpha, 2, axis=-1), alpha + np.radians(np.stack([b, np.where(free, 0.0, b)], axis=-1))
    up = np.radians(90.0 - a)[..., None]
    bend = np.radians(b)[..., None]
    if flags is None:
        side, folded = FREE_SIDES, up + FREE_FOLDS * bend
    else:
        folded = up + FOLDS * bend
        side = np.where(np.sin(folded) * np.where(flags, 1.0, -1.0)[..., None] >= 0.0, 1.0, -1.0)
    return side * up, side * folded


def _candidates(a: np.ndarray, b: np.ndarray, flags: np.ndarray | None, geo: ArmGeometry,
                frontal: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(2, T) targets -> the candidates of every 2D arm (`_keep`): joints (4, 2, T, B * K) (joint-major) clipped
    into the limits, unary costs (2, T, B * K), (2, T) bool whether some candidate shows the picture exactly, and
    (2, T, B * K) bool which candidates were clipped (do not show it exactly)."""
    sphi, cphi, lean_cost, _ = _leans()
    alpha, beta = _branches(a, b, flags, frontal)  # (2, T, B)
    upper = solve_upper((sphi, cphi * np.cos(alpha), cphi * np.sin(alpha)), geo)  # (2, P, 2, T, B): pitch, roll
    fore = solve_forearm(upper[0], upper[1], beta, geo)  # (2, C, P, 2, T, B): yaw, elbow
    low_upper, high_upper, low_fore, high_fore = geo.joint_bounds
    upper_in, fore_in = np.clip(upper, low_upper, high_upper), np.clip(fore, low_fore, high_fore)
    # how far outside [low, high] each joint is: |x - clip(x)|
    over_upper = np.abs(np.subtract(upper, upper_in, out=upper), out=upper)
    over_fore = np.abs(np.subtract(fore, fore_in, out=fore), out=fore)
    outside = np.add(over_upper[0], over_upper[1]) + over_fore[0]  # (C, P, 2, T, B)
    outside += over_fore[1]
    n_chi, n_phi, *shape = outside.shape
    exact = np.minimum.reduce(outside.reshape(n_chi * n_phi, -1), axis=0).reshape(shape).min(axis=-1) < 1e-12
    # rows of all leans per (arm, frame, branch), phi-major, to pick the cheapest
    cost = np.empty((*shape, n_phi, n_chi))
    np.degrees(outside.transpose(2, 3, 4, 1, 0), out=cost)
    cost = cost.reshape((*shape, -1))
    cost *= W_PICTURE
    cost += lean_cost.reshape(-1)
    if frontal:  # a nearly straight forearm shown straight costs its picture error (the forearm turned by |b|)
        cost += W_PICTURE * np.degrees(np.abs(beta - beta[..., :1]))[..., None]
    inexact = outside.transpose(2, 3, 4, 1, 0).reshape(cost.shape) > 1e-12
    near = np.zeros(cost.shape)
    if frontal:  # the body: touching costs W_COLLISION, nearness up to W_NEAR, as much as any picture error (so
        # clearance never beats an exact picture); the dataset's pictures (the ICDL data) are solved as before
        gap = _body_gap_of(upper_in, fore_in, geo).reshape(cost.shape)
        near += W_COLLISION * (gap < CLEARANCE_M) + W_NEAR * np.clip(NEAR_M - gap, 0.0, NEAR_M) / NEAR_M
        cost += near
        cost += W_NEAR * inexact
    keep = _keep(cost, n_phi if frontal else 0, n_chi)  # (2 * T * B, K)
    n_rows = cost.size // cost.shape[-1]
    rows = np.arange(n_rows)[:, None]  # flat (arm, frame, branch) index, to gather with np.take
    phi_at = keep // n_chi
    upper_at, fore_at = phi_at * n_rows + rows, ((keep - phi_at * n_chi) * n_phi + phi_at) * n_rows + rows
    q = np.empty((4, *keep.shape))
    upper_in.reshape(2, -1).take(upper_at, axis=1, out=q[:2])
    fore_in.reshape(2, -1).take(fore_at, axis=1, out=q[2:])
    q = q.reshape(4, *shape[:2], -1)
    cost = cost.take(rows * cost.shape[-1] + keep).reshape((*shape[:2], -1))
    kept_near = near.take(rows * near.shape[-1] + keep).reshape(cost.shape)
    inexact = inexact.take(rows * inexact.shape[-1] + keep).reshape(cost.shape)
    if not exact.all():  # out of reach: the picture error of the clipped candidates, to take the nearest
        arm, frame = np.nonzero(~exact)
        picture, diff = (arm_picture_frontal, wrapped_error) if frontal else (arm_picture, plain_error)
        shown_a, shown_b, shown_up = picture(np.moveaxis(q[:, arm, frame], 0, -1), geo)
        error = diff(shown_a, a[arm, frame, None]) + diff(shown_b, b[arm, frame, None])
        if flags is not None:
            error = error + (W_FLAG / W_PICTURE) * (shown_up != flags[arm, frame, None])
        cost[arm, frame] = W_PICTURE * error + kept_near[arm, frame]
    return q, cost, exact, inexact


def _body_gap_of(upper: np.ndarray, fore: np.ndarray, geo: ArmGeometry) -> np.ndarray:
    """``_candidates``' clipped (2, P, 2, T, B) pitch, roll and (2, C, P, 2, T, B) yaw, elbow -> (2, T, B, P, C) gap
    (m) of each candidate arm to the body (its picture alone says nothing about the body)."""
    n_chi, n_upper, n_branch = fore.shape[1], len(geo.upper_spheres), upper.shape[-1]
    q = np.empty((*upper.shape[2:], upper.shape[1], n_chi, 4))  # (2, T, B, P, C, 4)
    q[..., :2] = np.moveaxis(upper, (0, 1), (-1, -2))[..., None, :]
    q[..., 2:] = np.moveaxis(fore, (0, 1, 2), (-1, -2, -3))
    # the upper arm follows from the lean phi and the picture's upper-arm direction only: once per (arm, frame, phi)
    # where the branches share it; the forearm once per branch that differs from the first (the branches of a
    # frontal picture differ only where the arm is nearly straight)
    first = q[:, :, 0, :, :1]  # (2, T, P, 1, 4)
    shared = (upper == upper[..., :1]).all(axis=(0, 1))  # (2, T, B)
    gap = np.empty(q.shape[:-1])
    gap[:, :, 0] = _forearm_gap(q[:, :, 0], geo)
    for b in range(1, n_branch):
        same = shared[..., b] & (fore[..., b] == fore[..., 0]).all(axis=(0, 1, 2))  # (2, T)
        gap[:, :, b] = gap[:, :, 0]
        arm, frame = np.nonzero(~same)
        if arm.size:
            gap[arm, frame, b] = _forearm_gap(q[arm, frame, b], geo)
    upper_gap = body_gap(arm_spheres(first, geo)[..., :n_upper, :], geo)  # (2, T, P, 1)
    if not shared.all():
        arm, frame, b = np.nonzero(~shared)
        extra = body_gap(arm_spheres(q[arm, frame, b, :, :1], geo)[..., :n_upper, :], geo)
        gap[arm, frame, b] = np.minimum(gap[arm, frame, b], extra)
    return np.minimum(gap, upper_gap[:, :, None])


def _forearm_gap(q: np.ndarray, geo: ArmGeometry) -> np.ndarray:
    """(..., 4) left-arm joints -> (...,) gap (m) of the forearm's spheres to the body, exact below ``NEAR_M`` (above
    it, where only the cost's zero depends on it, a lower bound: the gap of one sphere holding them all)."""
    centre, radius = geo.forearm_bound
    _, elbow, fore = arm_frames(q, geo)
    bound = np.empty((*q.shape[:-1], 1, 4))
    bound[..., 0, :3] = elbow + fore @ centre
    bound[..., 0, 3] = radius
    gap = body_gap(bound, geo)
    near = gap < NEAR_M
    if near.any():
        gap[near] = body_gap(arm_spheres(q[near], geo)[..., len(geo.upper_spheres):, :], geo)
    return gap


def _keep(cost: np.ndarray, n_phi: int, n_chi: int) -> np.ndarray:
    """(..., P * C) costs (phi-major) -> (rows, KEEP + P) candidate indices: the ``KEEP`` cheapest, then (``n_phi``
    > 0) the cheapest of every upper-arm lean, so that the Viterbi pass can lean the arm forward where that keeps
    the joint path short (raising an arm overhead forward and up, not through ShoulderPitch's turn at the side) or
    clear of the body (forearms across the chest), even where leaning costs more in one frame."""
    rows = cost.reshape(-1, cost.shape[-1])
    cheapest = np.argpartition(rows, KEEP - 1, axis=-1)[:, :KEEP]
    if not n_phi:
        return cheapest
    per_lean = rows.reshape(len(rows), n_phi, n_chi).argmin(axis=-1) + n_chi * np.arange(n_phi)
    return np.concatenate([cheapest, per_lean], axis=1)


def _transitions(q: np.ndarray, dt: float, velocity: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(4, 2, T, K) candidates -> the squared-step and the too-fast costs (2, K, K_prev, T-1), single precision."""
    # joints first and frames last (long inner loops), single precision (costs, not joints: half the traffic)
    scaled = np.empty((*q.shape[:2], q.shape[3], q.shape[2]), dtype=np.float32)
    np.divide(q, (velocity * dt)[:, None, None, None], out=scaled.transpose(0, 1, 3, 2), casting="same_kind")
    ratio = scaled[:, :, :, None, 1:] - scaled[:, :, None, :, :-1]  # (4, 2, K, K_prev, T-1): step / limit
    np.abs(ratio, out=ratio)
    fast = np.maximum.reduce(ratio, axis=0)
    fast -= VELOCITY_FRACTION
    np.maximum(fast, 0.0, out=fast)
    fast *= W_FAST
    ratio *= ratio
    moves = np.add.reduce(ratio, axis=0)
    moves *= W_STEP
    return moves, fast


def _viterbi(transitions: tuple[np.ndarray, np.ndarray], cost: np.ndarray) -> np.ndarray:
    """``_transitions`` and (2, T, K) unary costs -> (2, T) chosen index per frame."""
    arms, frames, k = cost.shape
    moves, fast = transitions
    # the cost of each step (2, K, K_prev, T-1), summed in the frame-last layout of the transitions
    step = np.add(moves, cost.astype(np.float32)[:, 1:].transpose(0, 2, 1)[:, :, None, :])
    step += fast
    totals = np.empty((frames, arms, k), dtype=np.float32)  # best cost of a path ending in each candidate
    totals[0] = cost[:, 0]
    paths = np.empty((frames - 1, arms, k, k), dtype=np.float32)  # through each predecessor (T-1, 2, K_prev, K)
    # only the minima here: two numpy calls per frame on views listed at once (positional arguments: the keyword
    # parsing of ``reduce`` costs as much as the work); the back pointers below, in one call
    add, minimum = np.add, np.minimum.reduce
    for step_t, before, paths_t, after in zip(list(step.transpose(3, 0, 2, 1)), list(totals[:-1, :, :, None]),
                                              list(paths), list(totals[1:]), strict=True):
        add(step_t, before, paths_t)
        minimum(paths_t, 1, None, after)
    back = paths.argmin(axis=2).tolist()  # (T-1, 2, K) best predecessor
    path = []
    for arm, last in enumerate(totals[-1].argmin(axis=1).tolist()):  # plain lists: no per-frame numpy calls
        row = [last]
        for t in range(frames - 2, -1, -1):
            row.append(back[t][arm][row[-1]])
        path.append(row[::-1])
    return np.array(path, dtype=np.intp).reshape(arms, frames)


def _limit_steps(q: np.ndarray, dt: float, velocity: np.ndarray,
                 whole: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """(2, T, 4) -> every frame-to-frame step within VELOCITY_FRACTION of the limit, and (2, T) shortened.

    Each joint's step is clipped, or (``whole``) each arm's step is scaled as a whole: the arm stays on the way
    between the two poses, whose pictures are alike, instead of a mix of them (the elbow's picture off by tens of
    degrees where the shoulder is cut short and the elbow is not)."""
    max_step = VELOCITY_FRACTION * velocity * dt
    out = q.copy()
    shortened = np.zeros(q.shape[:2], dtype=bool)
    if not (np.abs(np.subtract(q[:, 1:], q[:, :-1])) > max_step).any():
        return out, shortened
    for t in range(1, q.shape[1]):
        step = q[:, t] - out[:, t - 1]
        if whole:
            clipped = step * np.minimum(1.0, (max_step / np.maximum(np.abs(step), 1e-12)).min(-1))[:, None]
        else:
            clipped = np.clip(step, -max_step, max_step)
        shortened[:, t] = (np.abs(step) > max_step).any(-1)
        out[:, t] = out[:, t - 1] + clipped
    return out, shortened


def _touching(q: np.ndarray, geo: ArmGeometry) -> tuple[np.ndarray, np.ndarray]:
    """(2, T, 4) joints -> the arms' spheres and (2, T) bool: closer than CLEARANCE_M to the body or each other."""
    spheres = arm_spheres(q, geo)
    touching = body_gap(spheres, geo) < CLEARANCE_M
    if (spheres[..., 1] - spheres[..., 3]).min() < CLEARANCE_M / 2:  # else each arm stays on its own side
        touching |= arms_gap(spheres[0], spheres[1]) < CLEARANCE_M
    return spheres, touching


def _hold_clear(q: np.ndarray, touching: np.ndarray) -> np.ndarray:
    """(2, T, 4) joints with (2, T) frames that touch replaced by the arm's previous clear frame (the first clear
    one for a touching start); an arm that touches in every frame hangs at ``HANGING``."""
    out = q.copy()
    for arm in range(q.shape[0]):
        clear = np.flatnonzero(~touching[arm])
        if clear.size:
            out[arm] = q[arm, clear[np.maximum(np.searchsorted(clear, np.arange(q.shape[1]), side="right") - 1, 0)]]
        else:
            out[arm] = HANGING
    return out


PLANAR_TO_ARMS = np.array([0, 2, 1, 3]), np.array([1.0, -1.0, -1.0, 1.0])  # planar columns -> a (L, R), b (L, R)


def retarget_3d(planar_deg: np.ndarray, arm_up: np.ndarray | None, fps: float, frontal: bool = False) -> Solution:
    """(T, 4) finite planar degrees and (T, 2) bool flags (None: either) -> one continuous 3D solution;
    ``frontal``: the angles are frontal ones (flags unused: the angles name the picture)."""
    geo = arm_geometry()
    planar = np.asarray(planar_deg, dtype=np.float64)
    columns, signs = PLANAR_TO_ARMS
    targets = (planar[:, columns] * signs).T
    a, b = targets[:2], targets[2:]  # (2, T) outward shoulder angles, bends
    flags = None if arm_up is None or frontal else np.asarray(arm_up, dtype=bool).T
    dt = 1.0 / fps
    q, cost, exact, inexact = _candidates(a, b, flags, geo, frontal)
    transitions = _transitions(q, dt, geo.velocity)
    arms, frames = np.arange(2)[:, None], np.arange(len(planar))[None]
    joints_last = q.transpose(1, 2, 3, 0)  # (2, T, K, 4) view
    for _ in range(4):  # repeat while a chosen arm touches the body or the other arm
        path = _viterbi(transitions, cost)
        best = joints_last[arms, frames, path]  # (2, T, 4)
        spheres, touching = _touching(best, geo)
        if not touching.any():
            break
        arm, frame = np.nonzero(touching)
        candidates = arm_spheres(joints_last[arm, frame], geo)  # (n, K, S, 4)
        other = spheres[1 - arm, frame][:, None]
        gap = np.minimum(body_gap(candidates, geo), arms_gap(candidates, other))
        cost[arm, frame] += W_COLLISION * (gap < CLEARANCE_M)
    # frontal: where every exact configuration is too near the body, the nearest clear picture is shown, and held
    held = exact & inexact[arms, frames, path] if frontal else np.zeros_like(touching)
    limited, shortened = _limit_steps(best, dt, geo.velocity, frontal)
    for _ in range(4):  # where every candidate touches, or a shortened step does: hold the last clear pose
        if shortened.any() or held.any():
            touching = _touching(limited, geo)[1]
        if not touching.any():
            break
        held |= touching
        limited, shortened = _limit_steps(_hold_clear(limited, touching), dt, geo.velocity, frontal)
    joints = np.zeros((len(planar), len(ARM_JOINTS)))
    joints[:, ARM_COLUMNS] = (limited * MIRROR[:, None]).transpose(1, 0, 2).reshape(len(planar), 8)
    return Solution(joints=joints, out_of_reach=~exact.T, velocity_shortened=shortened.T, held=held.T,
                    requested=np.stack([a, b], axis=1), frontal=frontal)


VIA_RAISE_DEG = (0.0, 30.0, 60.0)  # how much further forward a lead-in's via pose raises the upper arms
PATH_SAMPLES = 24  # poses checked per straight joint-space segment of a lead-in
_PITCH, _ELBOW_ROLL = (np.array([ARM_JOINTS.index(s + n) for s in SIDES]) for n in ("ShoulderPitch", "ElbowRoll"))


def touching_frames(joints: np.ndarray) -> np.ndarray:
    """(T, 10) arm joints -> (T,) bool: an arm's collision spheres closer than CLEARANCE_M to the body or to the
    other arm (the conservative check of the retargeting)."""
    return _touching(left_frame(np.asarray(joints, dtype=np.float64)), arm_geometry())[1].any(axis=0)


def clear_path(start: np.ndarray, goal: np.ndarray) -> np.ndarray:
    """(10,) arm joints -> (W, 10) poses to move through from ``start`` to ``goal`` (the last one) along straight
    joint-space segments, clear of the body and of the other arm where the sphere check finds a way.

    The goal alone where the straight move is clear; else first a via pose: the goal with its elbows unbent as at
    ``start`` and its upper arms raised forward by ``VIA_RAISE_DEG`` more (ShoulderPitch, within the limits), so
    the forearms fold in front of the body, not through it (a clap's or a fold's first pose seen from home).
    Where no option is clear, the one touching in the fewest checked poses.
    """
    start, goal = np.asarray(start, dtype=np.float64), np.asarray(goal, dtype=np.float64)
    lim = limit_arrays()
    options = [goal[None]]
    for raise_deg in VIA_RAISE_DEG:
        via = goal.copy()
        via[_ELBOW_ROLL] = start[_ELBOW_ROLL]
        via[_PITCH] = np.maximum(goal[_PITCH] - np.radians(raise_deg), lim["lower"][_PITCH] + MARGIN_RAD)
        options.append(np.stack([via, goal]))
    s = np.linspace(0.0, 1.0, PATH_SAMPLES)[:, None]
    touches = []
    for poses in options:
        corners = np.vstack([start[None], poses])
        path = np.vstack([a + s * (b - a) for a, b in pairwise(corners)])
        touches.append(int(touching_frames(path).sum()))
        if touches[-1] == 0:
            break
    return options[int(np.argmin(touches))]

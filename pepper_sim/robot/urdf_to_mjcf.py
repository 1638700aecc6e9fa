"""URDF to MJCF: yourdfpy parses the URDF, mujoco's MjSpec builds the model, the output is Menagerie style.

`convert_urdf` handles any URDF tree (revolute, continuous, prismatic and fixed joints). Joints not
kept (`joints=`) are frozen at 0: their child is welded to the parent at the joint's zero pose.
Mimic joints follow their master through an equality constraint when the master is kept. Bodies,
joints and actuators carry the URDF names; each link becomes a body whose frame is the URDF link
frame, so MuJoCo's body poses are the URDF's forward kinematics. The output has:

- ``<compiler angle="radian" autolimits="true">``, physics at 100 Hz with the implicitfast integrator;
- default classes ``visual`` (group 2, no contacts), ``collision`` (group 3) and one class per joint
  size (`pepper_sim.robot.mjcf_servo`) with armature, damping, the ``<position>`` servo gains and
  ``actuatorgravcomp``;
- one ``<position>`` actuator per kept joint, ctrlrange = joint range, forcerange = +-effort, and the
  joint's actuatorfrcrange = +-effort (servo plus gravity compensation); ``gravcomp="1"`` on every
  body with mass that a kept joint moves;
- custom numerics ``velocity_limit_<joint>`` (rad/s) for the URDF velocity limits MJCF lacks;
- sites at Pepper's shoulders, elbows and wrists and the ``CameraTop`` camera, where those links exist;
- contact excludes between bodies that meet at one joint centre (parent-child, and the grandparent
  too when the child's joint sits at its parent's origin, as in Pepper's 2-axis shoulders and elbows),
  and between bodies whose fallback shapes (below) already touch at ``home``;
- a ``home`` keyframe (`pepper_sim.robot.joints.HOME`, 0 clipped into range for other joints).

Mesh files that exist are used (STL, OBJ, MSH); a missing one becomes the link's equivalent-inertia
box and one warning lists them. The tree is placed so that ``base_footprint`` (on the floor) is at
the world origin when the URDF has that link.
"""

from __future__ import annotations

import os
import warnings
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from pepper_sim.errors import PepperSimError
from pepper_sim.robot.joints import CAMERA_LINKS, HOME, SITE_LINKS, VELOCITY_NUMERIC
from pepper_sim.robot.mjcf_geometry import GeomBuilder, inertia_tensor, pose
from pepper_sim.robot.mjcf_servo import ServoTuning

TIMESTEP = 0.01  # s, physics step (100 Hz, NAOqi's motor-loop cycle; 10 steps per 10 fps frame)
CAMERA_FOVY = 44.3  # deg, vertical field of view of Pepper's top camera (OV5640)
SITE_RADIUS = 0.012  # m
GROUND_LINK = "base_footprint"
MOVABLE = ("revolute", "continuous", "prismatic")
UNSUPPORTED = ("floating", "planar")


@dataclass(frozen=True)
class _Tree:
    """The URDF's kinematic tree: root link, child joints per link in file order, joint per child link."""

    root: str
    children: dict[str, list]
    parent_joint: dict[str, object]


def _tree(robot, src: str) -> _Tree:
    children: dict[str, list] = {link.name: [] for link in robot.links}
    parent_joint: dict[str, object] = {}
    for j in robot.joints:
        for end in (j.parent, j.child):
            if end not in children:
                raise PepperSimError(f"{src}: joint '{j.name}': link {end!r} is not defined")
        if j.child in parent_joint:
            raise PepperSimError(f"{src}: link '{j.child}': has two parent joints")
        children[j.parent].append(j)
        parent_joint[j.child] = j
    roots = [name for name in children if name not in parent_joint]
    if len(roots) != 1:
        raise PepperSimError(f"{src}: robot: needs exactly one root link, found {roots}")
    return _Tree(roots[0], children, parent_joint)


def _kept_joints(robot, joints: list[str] | None, src: str) -> tuple[list[str], dict[str, object]]:
    """Actuated kept joint names (URDF order) and kept mimic joints; validates the ``joints`` selection."""
    by_name = {j.name: j for j in robot.joints}
    movable = [j for j in robot.joints if j.type in MOVABLE]
    if joints is None:
        chosen = [j.name for j in movable if j.mimic is None]
    else:
        for name in joints:
            j = by_name.get(name)
            if j is None:
                raise PepperSimError(f"{src}: field 'joints': value {name!r} is not a joint of the URDF")
            if j.type not in MOVABLE:
                raise PepperSimError(f"{src}: field 'joints': value {name!r} is a {j.type} joint")
            if j.mimic is not None:
                raise PepperSimError(
                    f"{src}: field 'joints': value {name!r} mimics {j.mimic.joint!r}; keep the master joint"
                )
        chosen = [j.name for j in movable if j.name in set(joints)]
    for j in robot.joints:
        if j.type in UNSUPPORTED:
            raise PepperSimError(f"{src}: joint '{j.name}': type {j.type!r} is not supported")
    mimics = {j.name: j for j in movable if j.mimic is not None and j.mimic.joint in chosen}
    return chosen, mimics


def _origin(joint) -> np.ndarray:
    return np.eye(4) if joint.origin is None else np.asarray(joint.origin, dtype=float)


def _ground_pose(tree: _Tree) -> np.ndarray:
    """World pose of the root link such that the ground link (if any) sits at the origin, all joints at 0."""
    if GROUND_LINK not in tree.parent_joint:
        return np.eye(4)
    root_to_ground = np.eye(4)
    link = GROUND_LINK
    while link != tree.root:
        joint = tree.parent_joint[link]
        root_to_ground = _origin(joint) @ root_to_ground
        link = joint.parent
    return np.linalg.inv(root_to_ground)


def _inertia(body: mujoco.MjsBody, inertial) -> None:
    if inertial is None or not inertial.mass or inertial.mass <= 0:
        return
    frame = np.eye(4) if inertial.origin is None else np.asarray(inertial.origin, dtype=float)
    rot = frame[:3, :3]
    tensor = rot @ inertia_tensor(inertial) @ rot.T
    body.explicitinertial = True
    body.mass = float(inertial.mass)
    body.ipos = frame[:3, 3].tolist()
    body.fullinertia = [tensor[0, 0], tensor[1, 1], tensor[2, 2], tensor[0, 1], tensor[0, 2], tensor[1, 2]]


def _defaults(spec: mujoco.MjSpec, classes: list[str], tuning: ServoTuning) -> dict[str, mujoco.MjsDefault]:
    main = spec.default
    out = {}
    visual = spec.add_default("visual", main)
    visual.geom.contype = 0
    visual.geom.conaffinity = 0
    visual.geom.group = 2
    out["visual"] = visual
    collision = spec.add_default("collision", main)
    collision.geom.group = 3
    out["collision"] = collision
    for name in classes:
        gains = tuning.gains(name)
        d = spec.add_default(name, main)
        d.joint.armature = gains.armature
        d.joint.damping = [gains.damping, 0.0, 0.0]
        d.joint.actgravcomp = tuning.gravity_compensation
        d.actuator.set_to_position(kp=gains.kp, kv=gains.kv)
        out[name] = d
    return out


def _materials(spec: mujoco.MjSpec, robot) -> dict[str, list[float]]:
    """Named URDF materials with a colour, declared at robot level or inline in a visual (first wins)."""
    found: dict[str, list[float]] = {}
    inline = [v.material for link in robot.links for v in link.visuals if v.material is not None]
    for material in [*(robot.materials or []), *inline]:
        if material.name and material.color is not None and material.name not in found:
            found[material.name] = np.asarray(material.color.rgba, dtype=float).tolist()
    for name, rgba in found.items():
        spec.add_material(name=name, rgba=rgba)
    return found


def _add_joint(body: mujoco.MjsBody, joint, defaults: dict, tuning: ServoTuning, src: str) -> tuple | None:
    """Add a kept URDF joint to its child body; returns its range (None when unlimited)."""
    axis = np.asarray(joint.axis if joint.axis is not None else (1.0, 0.0, 0.0), dtype=float)
    norm = float(np.linalg.norm(axis))
    if not np.isfinite(norm) or norm == 0.0:
        raise PepperSimError(f"{src}: joint '{joint.name}': axis {axis.tolist()} has no direction")
    kind = mujoco.mjtJoint.mjJNT_SLIDE if joint.type == "prismatic" else mujoco.mjtJoint.mjJNT_HINGE
    mj = body.add_joint(name=joint.name, type=kind, axis=(axis / norm).tolist(),
                        default=defaults[tuning.size_class(_effort(joint))])
    if _effort(joint) > 0:
        mj.actfrcrange = [-_effort(joint), _effort(joint)]
    if joint.type == "continuous":
        return None
    if joint.limit is None or joint.limit.lower is None or joint.limit.upper is None:
        raise PepperSimError(f"{src}: joint '{joint.name}': a {joint.type} joint needs <limit lower upper>")
    lower, upper = float(joint.limit.lower), float(joint.limit.upper)
    if not lower < upper:
        raise PepperSimError(f"{src}: joint '{joint.name}': limit lower={lower} is not below upper={upper}")
    mj.range = [lower, upper]
    return lower, upper


def _effort(joint) -> float:
    return float(joint.limit.effort) if joint.limit is not None and joint.limit.effort else 0.0


def _build_bodies(spec: mujoco.MjSpec, robot, tree: _Tree, kept: set[str], defaults: dict, tuning: ServoTuning,
                  geoms: GeomBuilder, src: str) -> tuple[dict[str, tuple | None], list[str]]:
    """One body per link (depth first), kept joints, inertials, geoms, sites, camera; returns ranges and qpos order."""
    links = {link.name: link for link in robot.links}
    ranges: dict[str, tuple | None] = {}
    order: list[str] = []

    def build(parent: mujoco.MjsBody, link_name: str, world_pose: np.ndarray | None, moving: bool) -> None:
        joint = tree.parent_joint.get(link_name)
        # A joint not kept is frozen at 0: its child sits at the joint origin.
        pos, quat = pose(world_pose if joint is None else _origin(joint))
        body = parent.add_body(name=link_name, pos=pos, quat=quat)
        if joint is not None and joint.name in kept:
            ranges[joint.name] = _add_joint(body, joint, defaults, tuning, src)
            order.append(joint.name)
            moving = True
        link = links[link_name]
        _inertia(body, link.inertial)
        if moving and tuning.gravity_compensation and body.mass > 0:  # massless frames would only cost time
            body.gravcomp = 1.0
        for v in link.visuals:
            geoms.add(body, v, link.inertial, defaults["visual"], visual=True)
        for c in link.collisions:
            geoms.add(body, c, link.inertial, defaults["collision"], visual=False)
        for site, site_link in SITE_LINKS.items():
            if site_link == link_name:
                body.add_site(name=site, size=[SITE_RADIUS, 0, 0], group=4, rgba=[0.9, 0.2, 0.2, 1])
        if link_name in CAMERA_LINKS:
            cam = body.add_camera(name=CAMERA_LINKS[link_name], fovy=CAMERA_FOVY)
            cam.alt.type = mujoco.mjtOrientation.mjORIENTATION_XYAXES
            cam.alt.xyaxes = [0, -1, 0, 0, 0, 1]  # looks along the link's +x, image up = link +z
        for child in tree.children[link_name]:
            build(body, child.child, None, moving)

    build(spec.worldbody, tree.root, _ground_pose(tree), False)
    return ranges, order


def _actuators(spec: mujoco.MjSpec, kept: list[str], by_name: dict, ranges: dict, defaults: dict,
               tuning: ServoTuning) -> None:
    """One <position> servo per kept joint (ctrlrange = range, forcerange = +-effort) and its velocity numeric."""
    for name in kept:
        joint, effort = by_name[name], _effort(by_name[name])
        act = spec.add_actuator(name=name, target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT,
                                default=defaults[tuning.size_class(effort)])
        if ranges[name] is not None:
            act.ctrlrange = list(ranges[name])
        if effort > 0:
            act.forcerange = [-effort, effort]
        if joint.limit is not None and joint.limit.velocity:
            spec.add_numeric(name=VELOCITY_NUMERIC + name, data=[float(joint.limit.velocity)])


def _excludes(spec: mujoco.MjSpec, tree: _Tree, moving: set[str]) -> None:
    """Exclude contacts between each moving body and the bodies meeting it at its joint centre."""
    for child, joint in tree.parent_joint.items():
        if joint.name not in moving:
            continue
        link = joint.parent
        spec.add_exclude(bodyname1=link, bodyname2=child)
        at_centre = np.allclose(_origin(joint)[:3, 3], 0.0)
        while at_centre and link in tree.parent_joint:
            up = tree.parent_joint[link]
            spec.add_exclude(bodyname1=up.parent, bodyname2=child)
            at_centre = np.allclose(_origin(up)[:3, 3], 0.0)
            link = up.parent


def _compile(spec: mujoco.MjSpec, src: str) -> mujoco.MjModel:
    """Compile, turning MuJoCo's complaint (e.g. a massless moving link) into an error naming the URDF."""
    try:
        return spec.compile()
    except ValueError as exc:
        raise PepperSimError(f"{src}: MuJoCo rejects the converted model: {' '.join(str(exc).split())}") from exc


def _exclude_touching_fallbacks(spec: mujoco.MjSpec, bodies: set[str], src: str) -> None:
    """Exclude body pairs that touch at ``home`` through a fallback shape (a guess, not the robot's surface)."""
    model = _compile(spec, src)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    mujoco.mj_forward(model, data)
    pairs = set()
    for contact in data.contact[: data.ncon]:
        names = sorted(model.body(model.geom_bodyid[g]).name for g in (contact.geom1, contact.geom2))
        if bodies.intersection(names):
            pairs.add(tuple(names))
    for a, b in sorted(pairs):
        spec.add_exclude(bodyname1=a, bodyname2=b)


def _keyframe(spec: mujoco.MjSpec, kept: list[str], mimics: dict, ranges: dict, order: list[str]) -> None:
    """The ``home`` keyframe: `HOME` where named, else 0, clipped into range; mimic joints follow."""
    home = {}
    for name in kept:
        value = HOME.get(name, 0.0)
        home[name] = value if ranges[name] is None else float(np.clip(value, *ranges[name]))
    for name, j in mimics.items():
        home[name] = (j.mimic.multiplier if j.mimic.multiplier is not None else 1.0) * home[j.mimic.joint] + (
            j.mimic.offset or 0.0)
    spec.add_key(name="home", qpos=[home[n] for n in order], ctrl=[home[n] for n in kept])


def _polish(xml: str, header: str) -> str:
    """Menagerie touches MjSpec's writer lacks: explicit autolimits, ``<position>`` shortcuts, a header comment."""
    root = ET.fromstring(xml)
    compiler = root.find("compiler")
    if compiler is None:
        compiler = ET.Element("compiler")
        root.insert(0, compiler)
    compiler.set("autolimits", "true")
    for general in root.iter("general"):
        general.tag = "position"
        gain = general.attrib.pop("gainprm", None)
        bias = general.attrib.pop("biasprm", None)
        for attr in ("input", "biastype", "gaintype"):
            general.attrib.pop(attr, None)
        if gain is not None:
            general.set("kp", gain.split()[0])
        if bias is not None:
            kv = -float(bias.split()[2]) if len(bias.split()) > 2 else 0.0
            if kv:
                general.set("kv", f"{kv:g}")
    root.insert(0, ET.Comment(header))
    ET.indent(root, space="  ")
    return ET.tostring(root, encoding="unicode") + "\n"


def convert_urdf(
    urdf_path: str | os.PathLike[str],
    joints: list[str] | None = None,
    *,
    tuning: ServoTuning | None = None,
) -> str:
    """Convert a URDF into an MJCF string; ``joints`` picks the kept joints (default: every movable one)."""
    import yourdfpy

    path = Path(urdf_path)
    src = str(path)
    if not path.is_file():
        raise FileNotFoundError(f"{src}: URDF not found")
    tuning = tuning or ServoTuning()
    try:
        urdf = yourdfpy.URDF.load(
            str(path), build_scene_graph=False, load_meshes=False, build_collision_scene_graph=False
        )
    except Exception as exc:  # yourdfpy raises assorted parser errors
        raise PepperSimError(f"{src}: not a readable URDF ({exc})") from exc
    robot = urdf.robot
    tree = _tree(robot, src)
    kept, mimics = _kept_joints(robot, joints, src)
    by_name = {j.name: j for j in robot.joints}
    classes = sorted({tuning.size_class(_effort(by_name[n])) for n in kept}, key=("large", "medium", "small").index)

    spec = mujoco.MjSpec()
    spec.modelname = robot.name
    spec.compiler.degree = False
    spec.compiler.autolimits = True
    spec.compiler.balanceinertia = True
    spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
    spec.option.timestep = TIMESTEP
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    defaults = _defaults(spec, classes, tuning)
    geoms = GeomBuilder(spec, path.parent, _materials(spec, robot))
    kept_set = set(kept) | set(mimics)
    ranges, order = _build_bodies(spec, robot, tree, kept_set, defaults, tuning, geoms, src)
    _excludes(spec, tree, kept_set)
    _actuators(spec, kept, by_name, ranges, defaults, tuning)
    for name, j in mimics.items():
        multiplier = j.mimic.multiplier if j.mimic.multiplier is not None else 1.0
        spec.add_equality(type=mujoco.mjtEq.mjEQ_JOINT, name=f"mimic_{name}", name1=name, name2=j.mimic.joint,
                          objtype=mujoco.mjtObj.mjOBJ_JOINT, data=[j.mimic.offset or 0.0, multiplier] + [0.0] * 10)
    _keyframe(spec, kept, mimics, ranges, order)
    if geoms.fallback_bodies:
        _exclude_touching_fallbacks(spec, geoms.fallback_bodies, src)
    if geoms.missing:
        shown = ", ".join(geoms.missing[:3])
        warnings.warn(
            f"{src}: {len(geoms.missing)} mesh file(s) not found or not loadable (e.g. {shown}); "
            "replaced by primitive shapes (equivalent-inertia boxes)",
            stacklevel=2,
        )
    _compile(spec, src)  # validates the model before anything is written
    header = (
        f" Generated by `pepper-imitate build-model` (pepper_sim.robot.urdf_to_mjcf) from {path.name}; do not edit. "
        f"Kept joints: {len(kept)}; servo classes: "
        + "; ".join(f"{c} (kp={tuning.gains(c).kp:g}, kv={tuning.gains(c).kv:g}, armature="
                    f"{tuning.gains(c).armature:g}, damping={tuning.gains(c).damping:g})" for c in classes)
        + " "
    )
    return _polish(spec.to_xml(), header)

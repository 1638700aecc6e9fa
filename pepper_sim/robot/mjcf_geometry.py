"""URDF visual and collision elements as MjSpec geoms: primitives, meshes, and a fallback for missing meshes."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

MESH_SUFFIXES = (".stl", ".obj", ".msh")
FALLBACK_RADIUS = 0.01  # m, sphere used for a missing mesh on a link without inertial


def pose(matrix: np.ndarray | None) -> tuple[list[float], list[float]]:
    """(pos, quat w-x-y-z) of a 4x4 homogeneous transform (identity when None)."""
    if matrix is None:
        return [0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0]
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, np.ascontiguousarray(matrix[:3, :3], dtype=np.float64).ravel())
    return matrix[:3, 3].astype(float).tolist(), quat.tolist()


def resolve_mesh(filename: str, urdf_dir: Path) -> Path | None:
    """The mesh file named in a URDF (relative, ``file://`` or ``package://``), or None when absent."""
    if filename.startswith("file://"):
        candidates = [Path(filename[len("file://"):])]
    elif filename.startswith("package://"):
        rest = Path(filename[len("package://"):])
        tail = Path(*rest.parts[1:]) if len(rest.parts) > 1 else rest
        candidates = [base / p for base in (urdf_dir, *urdf_dir.parents[:2]) for p in (rest, tail)]
    else:
        candidates = [urdf_dir / filename]
    return next((c for c in candidates if c.is_file()), None)


@dataclass
class GeomBuilder:
    """Adds a link's URDF geometry to MjSpec bodies; remembers mesh assets and missing mesh files."""

    spec: mujoco.MjSpec
    urdf_dir: Path
    materials: dict[str, list[float]]
    missing: list[str] = field(default_factory=list)
    fallback_bodies: set[str] = field(default_factory=set)
    _meshes: dict[tuple[str, tuple[float, ...]], str] = field(default_factory=dict)

    def add(self, body: mujoco.MjsBody, element, inertial, default: mujoco.MjsDefault, visual: bool) -> None:
        """Add one URDF <visual>/<collision> element to ``body`` with the given default class."""
        pos, quat = pose(element.origin)
        geom = body.add_geom(default=default, pos=pos, quat=quat)
        g = element.geometry
        if g.box is not None:
            geom.type = mujoco.mjtGeom.mjGEOM_BOX
            geom.size = (np.asarray(g.box.size, dtype=float) / 2).tolist()
        elif g.cylinder is not None:
            geom.type = mujoco.mjtGeom.mjGEOM_CYLINDER
            geom.size = [float(g.cylinder.radius), float(g.cylinder.length) / 2, 0.0]
        elif g.sphere is not None:
            geom.type = mujoco.mjtGeom.mjGEOM_SPHERE
            geom.size = [float(g.sphere.radius), 0.0, 0.0]
        elif g.mesh is not None:
            self._mesh_or_fallback(geom, g.mesh, inertial)
        if visual:
            self._material(geom, element.material)

    def _mesh_or_fallback(self, geom: mujoco.MjsGeom, mesh, inertial) -> None:
        path = resolve_mesh(mesh.filename, self.urdf_dir)
        if path is not None and path.suffix.lower() in MESH_SUFFIXES:
            scale = np.broadcast_to(np.asarray(1.0 if mesh.scale is None else mesh.scale, dtype=float), (3,))
            key = (str(path), tuple(scale.tolist()))
            if key not in self._meshes:
                name = f"{path.stem}_{len(self._meshes)}"
                self.spec.add_mesh(name=name, file=str(path), scale=scale.tolist())
                self._meshes[key] = name
            geom.type = mujoco.mjtGeom.mjGEOM_MESH
            geom.meshname = self._meshes[key]
            return
        self.missing.append(mesh.filename)
        self.fallback_bodies.add(geom.parent.name)
        fallback_box(geom, inertial)

    def _material(self, geom: mujoco.MjsGeom, material) -> None:
        if material is None:
            return
        if material.name and material.name in self.materials:
            geom.material = material.name
        elif material.color is not None:
            geom.rgba = np.asarray(material.color.rgba, dtype=float).tolist()


def inertia_tensor(inertial) -> np.ndarray:
    """The 3x3 inertia of a URDF <inertial> (zeros when it gives none)."""
    return np.zeros((3, 3)) if inertial.inertia is None else np.asarray(inertial.inertia, dtype=float)


def fallback_box(geom: mujoco.MjsGeom, inertial) -> None:
    """Replace a missing mesh by the link's equivalent-inertia box at its centre of mass (or a small sphere)."""
    if inertial is None or not inertial.mass or inertial.mass <= 0:
        geom.type = mujoco.mjtGeom.mjGEOM_SPHERE
        geom.size = [FALLBACK_RADIUS, 0.0, 0.0]
        return
    moments, axes = np.linalg.eigh(inertia_tensor(inertial))
    if np.linalg.det(axes) < 0:
        axes[:, 0] = -axes[:, 0]
    total = moments.sum()
    half = np.sqrt(np.maximum(6.0 * (total - 2.0 * moments) / inertial.mass, 0.0)) / 2.0
    frame = np.eye(4) if inertial.origin is None else np.asarray(inertial.origin, dtype=float)
    box = np.eye(4)
    box[:3, :3] = frame[:3, :3] @ axes
    box[:3, 3] = frame[:3, 3]
    pos, quat = pose(box)
    geom.type = mujoco.mjtGeom.mjGEOM_BOX
    geom.size = np.maximum(half, FALLBACK_RADIUS / 2).tolist()
    geom.pos, geom.quat = pos, quat

"""The MuJoCo model's bodies in Rerun: static geom shapes in body frames, a framing camera,
and the bodies' poses per chunk."""

from __future__ import annotations

import numpy as np

from flexbed.traces.rrd import rr

__all__ = ["camera", "geom_archetype", "log_geometry", "send_poses", "xyzw"]


def geom_archetype(model, g: int):
    """A Rerun shape for MuJoCo geom ``g`` in its body frame, or None for unsupported types."""
    import mujoco

    size, rgba = model.geom_size[g], model.geom_rgba[g]
    kind = model.geom_type[g]
    color = [np.clip(rgba, 0, 1).tolist()]
    if kind == mujoco.mjtGeom.mjGEOM_CAPSULE:
        return rr.Capsules3D(
            lengths=[2 * size[1]], radii=[size[0]], translations=[[0, 0, -size[1]]], colors=color
        )
    if kind == mujoco.mjtGeom.mjGEOM_CYLINDER:
        return rr.Cylinders3D(lengths=[2 * size[1]], radii=[size[0]], colors=color)
    if kind == mujoco.mjtGeom.mjGEOM_BOX:
        return rr.Boxes3D(half_sizes=[size], colors=color)
    if kind == mujoco.mjtGeom.mjGEOM_SPHERE:
        return rr.Ellipsoids3D(half_sizes=[[size[0]] * 3], colors=color)
    return None


def xyzw(wxyz: np.ndarray) -> np.ndarray:
    return np.asarray(wxyz)[..., [1, 2, 3, 0]]


def log_geometry(rec, model) -> tuple[str, ...]:
    """Log every supported geom of ``model`` under ``world/<body>/<geom>`` (static) and
    return the names of the moving bodies (body 1 … nbody − 1), in MuJoCo's order."""
    import mujoco

    bodies = tuple(
        mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, b) or f"body{b}"
        for b in range(1, model.nbody)
    )
    rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    for g in range(model.ngeom):
        shape = geom_archetype(model, g)
        if shape is None:
            continue
        b = int(model.geom_bodyid[g])
        body = "world" if b == 0 else f"world/{bodies[b - 1]}"
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g) or f"geom{g}"
        entity = f"{body}/{name}"
        rec.log(
            entity,
            rr.Transform3D(translation=model.geom_pos[g], quaternion=xyzw(model.geom_quat[g])),
            static=True,
        )
        rec.log(entity, shape, static=True)
    return bodies


def send_poses(rec, bodies: tuple[str, ...], pose: np.ndarray, indexes) -> None:
    """The poses (7 columns per body: position, wxyz quaternion) of one chunk."""
    for i, body in enumerate(bodies):
        p = pose[:, 7 * i : 7 * i + 7]
        rec.send_columns(
            f"world/{body}",
            indexes=indexes,
            columns=rr.Transform3D.columns(translation=p[:, :3], quaternion=xyzw(p[:, 3:])),
        )


def camera(model):
    """A camera that frames the model's bodies: MuJoCo's own centre and extent of the model,
    seen from the front (−y; the joints turn about y) and a little above."""
    import rerun.blueprint as rrb

    center = np.asarray(model.stat.center, dtype=float)
    extent = float(model.stat.extent) or 1.0
    direction = np.array([0.25, -1.0, 0.35])
    eye = center + 1.1 * extent * direction / np.linalg.norm(direction)
    return rrb.EyeControls3D(position=eye, look_target=center, eye_up=[0.0, 0.0, 1.0])

"""Rigid-robot quantities from the robot's own (original, untransformed) MuJoCo model.

All functions take the rigid model, a full ``qpos`` of it (the link pose, other coordinates as
given) and the dof addresses of the selected joints. Nothing here runs inside a simulation step.

* :func:`link_inertia`: ``H_jj = M_jj(q) − armature_j``, the link-side inertia joint j sees with
  every other joint held (``mj_fullM``);
* :func:`holding_torque`: the joint torques that hold the robot at rest at ``q``
  (``mj_inverse`` with q̇ = q̈ = 0: gravity, springs, gravity compensation; MuJoCo's bias and
  passive forces);
* :func:`inverse_dynamics`: ``mj_inverse`` along a joint-space reference, with the model's
  armature and damping on the selected joints replaced by the motor side's J and B:
  ``u_ff = qfrc_inverse + (J − armature) q̈ + (B − damping) q̇``.
"""

from __future__ import annotations

import mujoco
import numpy as np

__all__ = ["holding_torque", "inverse_dynamics", "link_inertia"]


def link_inertia(rigid: mujoco.MjModel, qpos: np.ndarray, dofs: np.ndarray) -> np.ndarray:
    d = mujoco.MjData(rigid)
    d.qpos[:] = qpos
    mujoco.mj_forward(rigid, d)
    M = np.zeros((rigid.nv, rigid.nv))
    mujoco.mj_fullM(rigid, d, M)
    return np.diag(M)[dofs] - rigid.dof_armature[dofs]


def holding_torque(rigid: mujoco.MjModel, qpos: np.ndarray, dofs: np.ndarray) -> np.ndarray:
    d = mujoco.MjData(rigid)
    d.qpos[:] = qpos
    mujoco.mj_inverse(rigid, d)
    return d.qfrc_inverse[dofs].copy()


def inverse_dynamics(
    rigid: mujoco.MjModel,
    qpos0: np.ndarray,
    qadr: np.ndarray,
    dofs: np.ndarray,
    q: np.ndarray,
    qd: np.ndarray,
    qdd: np.ndarray,
    J: np.ndarray,
    B: np.ndarray,
) -> np.ndarray:
    """``u_ff`` rows (motor torque on θ) for reference rows ``q, q̇, q̈`` of the selected joints
    (other coordinates at ``qpos0``, at rest)."""
    d = mujoco.MjData(rigid)
    out = np.empty_like(np.asarray(q, float))
    extra_J = J - rigid.dof_armature[dofs]
    extra_B = B - rigid.dof_damping[dofs]
    for i in range(len(q)):
        d.qpos[:] = qpos0
        d.qvel[:] = 0.0
        d.qacc[:] = 0.0
        d.qpos[qadr], d.qvel[dofs], d.qacc[dofs] = q[i], qd[i], qdd[i]
        mujoco.mj_inverse(rigid, d)
        out[i] = d.qfrc_inverse[dofs] + extra_J * qdd[i] + extra_B * qd[i]
    return out

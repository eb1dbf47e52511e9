"""MuJoCo-side helpers for the two-joint flexible arm ``mjcf/arm2``.

* :func:`arm2_spec` / :func:`build_arm2`: the flexible model with :class:`Arm2Params` applied;
  generalized coordinates ``(θ_1, x_1, θ_2, x_2)``, link angles ``q_j = θ_j − x_j``.
* :func:`build_rigid_arm2`: the **rigid copy** – the same spec with the torsion hinges deleted,
  so its coordinates are the link angles ``q = (q_1, q_2)`` (motor and link rigidly joined). Its
  inverse dynamics ``mj_inverse`` gives the motor torque that moves the rigid arm along a
  reference,

      u_ff = (M(q) + J) q̈ + c(q, q̇) + g(q) + B q̇,

  and the transmitted joint torque ``τ_ff = u_ff − J q̈ − B q̇`` (what the compliant hinge must
  carry if the arm is to follow ``q`` with ``x`` quasi-static). Compile it before any Python
  callback is installed (see :mod:`flexbed.sim.callbacks`).
* :func:`feedforward_table`: ``u_ff``, ``τ_ff`` and the end-effector reference on a time grid.
* :func:`inertia_bounds`: ``Hmin``/``Hmax`` of the link-side inertia seen by each joint, from
  ``mj_fullM`` of the rigid copy over a grid of configurations and payload masses.

Nothing here is called inside a simulation step.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

import mujoco
import numpy as np

from flexbed.sim.models import INTEGRATORS, Integrator, require_time_step
from hysteresis import require
from mjcf import model_path

__all__ = [
    "JOINTS",
    "Arm2Params",
    "FeedForward",
    "InertiaBounds",
    "arm2_spec",
    "build_arm2",
    "build_rigid_arm2",
    "coupled_closed_loop",
    "end_effector_positions",
    "feedforward_table",
    "gravity_stiffness",
    "gravity_torque",
    "inertia_bounds",
    "link_mass_matrix",
    "motor_inertias",
]

#: Joint indices ``1, 2`` of the MJCF names (``motor_j``, ``torsion_j``, ``link_angle_j``).
JOINTS = (1, 2)
_PAYLOAD_RADIUS = 0.05  # payload sphere radius in the MJCF [m]


@dataclass(frozen=True)
class Arm2Params:
    """Physical parameters of ``mjcf/arm2`` that are not fixed in the MJCF.

    rotor_inertia_j: motor rotor inertia J_m [kg m²]; gear_ratio_j: N; the reflected rotor
    inertia ``N² J_m`` is the motor hinge's armature. payload_mass: tip payload [kg] (a sphere
    of radius 0.05 m, I = 2/5 m r²). B_j: motor viscous friction [N m s/rad] (joint damping).
    u_max_j: motor torque limit at the gear output [N m] (0 = unlimited). dt, integrator: MuJoCo.
    """

    rotor_inertia_1: float = 1e-4
    gear_ratio_1: float = 100.0
    rotor_inertia_2: float = 4e-5
    gear_ratio_2: float = 100.0
    payload_mass: float = 1.0
    B_1: float = 0.0
    B_2: float = 0.0
    u_max_1: float = 300.0
    u_max_2: float = 100.0
    dt: float = 1e-4
    integrator: Integrator = "rk4"

    def __post_init__(self) -> None:
        for name in ("rotor_inertia_1", "rotor_inertia_2", "gear_ratio_1", "gear_ratio_2"):
            v = getattr(self, name)
            require(math.isfinite(v) and v > 0, f"need {name} > 0, got {name}={v}")
        for name in ("payload_mass", "B_1", "B_2", "u_max_1", "u_max_2"):
            v = getattr(self, name)
            require(math.isfinite(v) and v >= 0, f"need {name} >= 0, got {name}={v}")
        require_time_step(self.dt)
        require(
            self.integrator in INTEGRATORS,
            f"unknown integrator '{self.integrator}'; choose one of {', '.join(INTEGRATORS)}",
        )

    def armature(self, j: int) -> float:
        """Reflected rotor inertia ``N_j² J_m,j``."""
        return getattr(self, f"gear_ratio_{j}") ** 2 * getattr(self, f"rotor_inertia_{j}")


def arm2_spec(params: Arm2Params) -> mujoco.MjSpec:
    """The ``mjcf/arm2`` scene with ``params`` applied (not compiled)."""
    spec = mujoco.MjSpec.from_file(str(model_path("arm2")))
    for j in JOINTS:
        motor = spec.joint(f"motor_{j}")
        motor.armature = params.armature(j)
        motor.damping[0] = getattr(params, f"B_{j}")
        act = spec.actuator(f"motor_{j}")
        u_max = getattr(params, f"u_max_{j}")
        if u_max > 0:
            act.ctrlrange = [-u_max, u_max]
            act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
        else:
            act.ctrllimited = mujoco.mjtLimited.mjLIMITED_FALSE
    payload = spec.body("payload")
    payload.mass = params.payload_mass
    payload.inertia = [0.4 * params.payload_mass * _PAYLOAD_RADIUS**2] * 3
    spec.option.timestep = params.dt
    spec.option.integrator = INTEGRATORS[params.integrator]
    return spec


def build_arm2(params: Arm2Params) -> mujoco.MjModel:
    """Compiled flexible arm."""
    return arm2_spec(params).compile()


def build_rigid_arm2(params: Arm2Params) -> mujoco.MjModel:
    """Compiled rigid copy: torsion hinges (and what refers to them) deleted; ``qpos = q``."""
    spec = arm2_spec(params)
    for sensor in list(spec.sensors):
        if sensor.name.startswith(("torsion", "link_angle", "link_velocity")):
            spec.delete(sensor)
    for tendon in list(spec.tendons):
        spec.delete(tendon)
    for key in list(spec.keys):
        spec.delete(key)
    for j in JOINTS:
        spec.delete(spec.joint(f"torsion_{j}"))
    return spec.compile()


def motor_inertias(model: mujoco.MjModel) -> np.ndarray:
    """Motor-side inertia ``J_j`` = armature + the motor body's own inertia about its axis."""
    out = []
    for j in JOINTS:
        jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, f"motor_{j}")
        body = model.jnt_bodyid[jid]
        out.append(float(model.dof_armature[model.jnt_dofadr[jid]] + model.body_inertia[body][1]))
    return np.array(out)


def _qdof(rigid: mujoco.MjModel) -> np.ndarray:
    return np.array(
        [
            rigid.jnt_dofadr[mujoco.mj_name2id(rigid, mujoco.mjtObj.mjOBJ_JOINT, f"motor_{j}")]
            for j in JOINTS
        ]
    )


def gravity_torque(rigid: mujoco.MjModel, q: Sequence[float]) -> np.ndarray:
    """``g(q)``: the motor torques that hold the rigid arm at rest at ``q``."""
    d = mujoco.MjData(rigid)
    d.qpos[:] = q
    mujoco.mj_inverse(rigid, d)
    return d.qfrc_inverse[_qdof(rigid)].copy()


@dataclass(frozen=True, eq=False)
class FeedForward:
    """Rigid-body inverse dynamics along a link reference, sampled on a time grid.

    Rows ``n`` at ``t_n``: ``u`` motor torque u_ff, ``tau`` joint torque τ_ff = u_ff − J q̈ − B q̇,
    ``ee`` end-effector position (x, y, z) at the reference.
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    u: np.ndarray
    tau: np.ndarray
    ee: np.ndarray


def feedforward_table(
    rigid: mujoco.MjModel, t: np.ndarray, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray
) -> FeedForward:
    """``mj_inverse`` of the rigid copy at every row of ``(q, q̇, q̈)`` (shape ``(n, 2)``)."""
    d = mujoco.MjData(rigid)
    dof = _qdof(rigid)
    J = motor_inertias(rigid)
    B = rigid.dof_damping[dof]
    sid = mujoco.mj_name2id(rigid, mujoco.mjtObj.mjOBJ_SITE, "end_effector")
    n = len(t)
    u, ee = np.empty((n, 2)), np.empty((n, 3))
    for i in range(n):
        d.qpos[dof], d.qvel[dof], d.qacc[dof] = q[i], qd[i], qdd[i]
        mujoco.mj_inverse(rigid, d)
        u[i] = d.qfrc_inverse[dof]
        ee[i] = d.site_xpos[sid]
    tau = u - J * qdd - B * qd
    return FeedForward(np.asarray(t, float), q.copy(), qd.copy(), qdd.copy(), u, tau, ee)


def end_effector_positions(rigid: mujoco.MjModel, q: np.ndarray) -> np.ndarray:
    """Forward kinematics of the end-effector site for each row of ``q``."""
    d = mujoco.MjData(rigid)
    dof = _qdof(rigid)
    sid = mujoco.mj_name2id(rigid, mujoco.mjtObj.mjOBJ_SITE, "end_effector")
    out = np.empty((len(q), 3))
    for i, qi in enumerate(q):
        d.qpos[dof] = qi
        mujoco.mj_kinematics(rigid, d)
        out[i] = d.site_xpos[sid]
    return out


@dataclass(frozen=True)
class InertiaBounds:
    """Link-side inertia seen by each joint, over configurations and payload masses.

    With the link-side mass matrix ``H(q) = M_rigid(q) − diag(J)``: ``diag_*`` is ``H_jj(q)``,
    the other link held (the per-joint design model); ``free_*`` is ``1 / (H⁻¹)_jj``, the other
    link free (the Schur complement, the smallest inertia a joint can see).
    ``H_min = free_min`` and ``H_max = diag_max`` bound both.
    """

    diag_min: tuple[float, float]
    diag_max: tuple[float, float]
    free_min: tuple[float, float]
    free_max: tuple[float, float]
    payload_range: tuple[float, float]
    n_grid: int

    @property
    def H_min(self) -> tuple[float, float]:
        return self.free_min

    @property
    def H_max(self) -> tuple[float, float]:
        return self.diag_max

    def to_json(self) -> dict[str, object]:
        return {
            "H_min": list(self.H_min),
            "H_max": list(self.H_max),
            "diag_min": list(self.diag_min),
            "diag_max": list(self.diag_max),
            "free_min": list(self.free_min),
            "free_max": list(self.free_max),
            "payload_range": list(self.payload_range),
            "n_grid": self.n_grid,
        }


def inertia_bounds(
    params: Arm2Params, payload_range: tuple[float, float] | None = None, n_grid: int = 72
) -> InertiaBounds:
    """Bounds of ``H_j(q)`` from ``mj_fullM`` of the rigid copy.

    Grid: ``q_1, q_2`` each over ``[−π, π)`` in ``n_grid`` points (even, so that the extremes
    q_2 ∈ {0, π} of the planar two-link H(q) are on it), payload masses at both ends
    of ``payload_range`` (default: just ``params.payload_mass``; the payload adds a positive
    semidefinite term to H(q), so ``H_jj`` and ``1/(H⁻¹)_jj`` grow with it and the ends bound
    them). Rigid-arm motor-side inertia ``J_j`` is subtracted (armature and
    motor body), so ``H`` is the link side only, as in the VTS paper's ``H q̈``.
    """
    require(n_grid >= 4, f"need n_grid >= 4, got {n_grid}")
    lo, hi = payload_range or (params.payload_mass, params.payload_mass)
    require(0 <= lo <= hi, f"need 0 <= payload min <= max, got {lo}, {hi}")
    grid = np.linspace(-math.pi, math.pi, n_grid, endpoint=False)
    diag, free = [], []
    for mass in sorted({lo, hi}):
        rigid = build_rigid_arm2(replace(params, payload_mass=mass))
        d = mujoco.MjData(rigid)
        dof = _qdof(rigid)
        J = motor_inertias(rigid)
        M = np.zeros((rigid.nv, rigid.nv))
        for q1 in grid:
            for q2 in grid:
                d.qpos[dof] = (q1, q2)
                mujoco.mj_forward(rigid, d)
                mujoco.mj_fullM(rigid, d, M)
                H = M[np.ix_(dof, dof)] - np.diag(J)
                diag.append(np.diag(H))
                free.append(1.0 / np.diag(np.linalg.inv(H)))
    diag_a, free_a = np.array(diag), np.array(free)
    t2 = lambda a: (float(a[0]), float(a[1]))  # noqa: E731
    return InertiaBounds(
        t2(diag_a.min(0)),
        t2(diag_a.max(0)),
        t2(free_a.min(0)),
        t2(free_a.max(0)),
        (float(lo), float(hi)),
        n_grid,
    )


def link_mass_matrix(rigid: mujoco.MjModel, q: Sequence[float]) -> np.ndarray:
    """Link-side mass matrix ``H(q) = M_rigid(q) − diag(J)`` (``mj_fullM`` of the rigid copy)."""
    d = mujoco.MjData(rigid)
    dof = _qdof(rigid)
    d.qpos[dof] = q
    mujoco.mj_forward(rigid, d)
    M = np.zeros((rigid.nv, rigid.nv))
    mujoco.mj_fullM(rigid, d, M)
    return M[np.ix_(dof, dof)] - np.diag(motor_inertias(rigid))


def gravity_stiffness(rigid: mujoco.MjModel, q: Sequence[float], step: float = 1e-6) -> np.ndarray:
    """``∂g/∂q`` at ``q`` by central differences of :func:`gravity_torque`."""
    q = np.asarray(q, float)
    cols = []
    for i in range(len(q)):
        dq = np.zeros_like(q)
        dq[i] = step
        cols.append((gravity_torque(rigid, q + dq) - gravity_torque(rigid, q - dq)) / (2 * step))
    return np.column_stack(cols)


def coupled_closed_loop(
    H: np.ndarray,
    G: np.ndarray,
    J: np.ndarray,
    K: np.ndarray,
    D: np.ndarray,
    B: np.ndarray,
    Kp: np.ndarray,
    Kd: np.ndarray,
    L: np.ndarray,
    feedback: Sequence[str],
) -> np.ndarray:
    """System matrix of the coupled arm linearised at rest, state ``[q, q̇, θ, θ̇, x̃]`` (5N).

    The N-joint version of the VTS paper's A (35), with the off-diagonal inertia and the
    gravity stiffness ``G = ∂g/∂q`` that the per-joint analysis leaves out::

        H q̈ + G q = K (θ − q) + D (θ̇ − q̇)
        J θ̈ = −Kp θ − Kd θ̇ + Kp s x̂ − K (θ − q) − D (θ̇ − q̇) − B θ̇
        x̃̇ = L (θ − q − x̃)                                        (32)

    with ``x̂ = x̃`` (vts), ``θ − q`` (encoder) or ``s = 0`` (none). K: incremental stiffness.
    """
    n = len(J)
    One, Z = np.eye(n), np.zeros((n, n))
    Hi = np.linalg.inv(H)
    Ji = np.diag(1.0 / np.asarray(J))
    K, D, B = np.diag(K), np.diag(D), np.diag(B)
    Kp, Kd, L = np.diag(Kp), np.diag(Kd), np.diag(L)
    s_vts = np.diag([1.0 if f == "vts" else 0.0 for f in feedback])
    s_enc = np.diag([1.0 if f == "encoder" else 0.0 for f in feedback])
    rows = [
        [Z, One, Z, Z, Z],
        [-Hi @ (G + K), -Hi @ D, Hi @ K, Hi @ D, Z],
        [Z, Z, Z, One, Z],
        [
            Ji @ (K - Kp @ s_enc),
            Ji @ D,
            -Ji @ (K + Kp - Kp @ s_enc),
            -Ji @ (D + Kd + B),
            Ji @ Kp @ s_vts,
        ],
        [-L, Z, L, Z, -L],
    ]
    return np.block(rows)

"""Independent checks of the robot transform on robots nobody here wrote (Gymnasium's models).

* :func:`rigid_convergence`: the transformed robot with linear joints ``τ = k x`` under the same
  open-loop actuator commands as the original rigid model; the largest link-angle difference
  over the run must fall like 1/k as k → ∞ (the rigid model is the limit).
* :func:`energy_balance`: per joint j, from the recorded run (trapezoidal rule),

      W_in,j = ∫ u_j θ̇_j = Σ_i u_j,i (θ_j,i+1 − θ_j,i)
             = Δ(½ J_j θ̇_j²) + ∫ B_j θ̇_j² + Δ(½ k_j x_j²) + ∫ D_j ẋ_j² + W_link,j

  with ``W_link,j = ∫ τ_j q̇_j`` the work the joint passes to the links, and for the whole robot
  ``Σ_j W_link,j = Δ(E_kin − Σ ½ J_j θ̇_j² + E_pot)`` (MuJoCo's own energy, ``mjENBL_ENERGY``).
  The motor balance follows from the Lagrangian with the rotor's ½ J θ̇² (armature). The
  command is held over each step, so the work in is summed exactly; the other integrals use
  the trapezoidal rule, so the residuals fall as dt².

``python -m flexbed.studies.robot_checks`` prints both tables for pusher and walker2d.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

import mujoco
import numpy as np

from flexbed.sim.plant import CompliantJoint, Plant
from flexbed.sim.robot_dynamics import link_inertia
from flexbed.sim.robot_transform import RobotModel, compile_spec, load_spec, transform
from hysteresis import JointTorqueLaw

__all__ = ["energy_balance", "gymnasium_model", "rigid_convergence", "test_commands"]


def gymnasium_model(name: str) -> str:
    """Path of a model bundled with the installed gymnasium package."""
    import gymnasium

    return os.path.join(os.path.dirname(gymnasium.__file__), "envs", "mujoco", "assets", name)


def test_commands(m: mujoco.MjModel, actuators: list[int], t: float, scale: float) -> np.ndarray:
    """Smooth open-loop commands: ``scale · half-range · sin(2π f_i t + φ_i)`` per actuator,
    distinct frequencies 1.3, 1.7, … Hz (``scale · 1`` where the actuator is unlimited)."""
    out = np.empty(len(actuators))
    for i, a in enumerate(actuators):
        half = 0.5 * float(np.diff(m.actuator_ctrlrange[a])[0]) if m.actuator_ctrllimited[a] else 1
        out[i] = scale * half * math.sin(2 * math.pi * (1.3 + 0.4 * i) * t + 0.7 * i)
    return out


def _prepare(path: str, k: float, D: float, dt: float, start: dict[str, float] | None):
    spec = load_spec(path)
    spec.option.timestep = dt
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_RK4
    rigid_spec = load_spec(path)
    rigid_spec.option.timestep = dt
    rigid_spec.option.integrator = mujoco.mjtIntegrator.mjINT_RK4
    rigid = compile_spec(rigid_spec, path)
    _, robot = transform(spec, None, nuserdata=0, what=path)
    law = JointTorqueLaw.linear(k, D)
    plant = Plant(robot.model, [CompliantJoint(j.torsion, law) for j in robot.joints])
    qpos0 = rigid.qpos0.copy()
    for name, value in (start or {}).items():
        qpos0[rigid.jnt_qposadr[mujoco.mj_name2id(rigid, mujoco.mjtObj.mjOBJ_JOINT, name)]] = value
    plant.reset(qpos=robot.flexible_qpos(qpos0, np.zeros(len(robot.joints))))
    return rigid, robot, plant, qpos0


def _actuator_ids(m: mujoco.MjModel, robot: RobotModel) -> list[int]:
    """The selected joints' actuators (the transform keeps every actuator's id)."""
    return [j.actuator_id for j in robot.joints]


def stable_dt(
    path: str, k: float, start: dict[str, float] | None = None, cfl: float = 0.3
) -> float:
    """A step that resolves the fastest motor–link mode ``√(k (1/J + 1/H))`` (RK4)."""
    rigid, robot, _, qpos0 = _prepare(path, 1.0, 0.0, 1e-4, start)
    dofs = np.array([j.rigid_dadr for j in robot.joints])
    H = link_inertia(rigid, qpos0, dofs)
    J = np.array([j.armature for j in robot.joints])
    w = math.sqrt(k * float(np.max(1 / J + 1 / H)))
    return min(1e-4, cfl / w)


@dataclass(frozen=True)
class Convergence:
    k: float
    dt: float
    max_error: float  # max over time and joints of |q_flex − q_rigid| [rad]
    worst_joint: str


def rigid_convergence(
    path: str,
    k: float,
    duration: float,
    scale: float = 0.3,
    start: dict[str, float] | None = None,
    dt: float | None = None,
) -> Convergence:
    """Flexible (linear joints k, no damping) vs rigid under the same commands (module doc)."""
    dt = stable_dt(path, k, start) if dt is None else dt
    rigid, robot, plant, qpos0 = _prepare(path, k, 0.0, dt, start)
    d_r = mujoco.MjData(rigid)
    d_r.qpos[:] = qpos0
    rigid.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_AUTORESET
    acts_r = _actuator_ids(rigid, robot)
    acts_f = _actuator_ids(plant.model, robot)
    link = np.array(
        [mujoco.mj_name2id(plant.model, mujoco.mjtObj.mjOBJ_TENDON, j.link) for j in robot.joints]
    )
    qadr_r = np.array([j.rigid_qadr for j in robot.joints])
    n = round(duration / dt)
    worst = np.zeros(len(robot.joints))
    d = plant.data
    with plant.callback_installed():
        plant.refresh()
        for i in range(n):
            u = test_commands(rigid, acts_r, i * dt, scale)
            d_r.ctrl[acts_r] = u
            d.ctrl[acts_f] = u
            mujoco.mj_step(rigid, d_r)
            plant.step()
            mujoco.mj_kinematics(plant.model, d)
            mujoco.mj_tendon(plant.model, d)
            err = np.abs(d.ten_length[link] - d_r.qpos[qadr_r])
            np.maximum(worst, err, out=worst)
    if not np.all(np.isfinite(worst)):
        raise FloatingPointError(f"{path}: non-finite state at k={k:g}")
    j = int(np.argmax(worst))
    return Convergence(k, dt, float(worst[j]), robot.joints[j].name)


@dataclass(frozen=True)
class EnergyBalance:
    """Per joint: work in and its parts [J]; ``residual`` = W_in − Σ parts; and the links'."""

    names: tuple[str, ...]
    work_in: np.ndarray
    rotor_kinetic: np.ndarray
    motor_friction: np.ndarray
    elastic: np.ndarray
    joint_damping: np.ndarray
    to_links: np.ndarray
    residual: np.ndarray
    links_residual: float  # Σ W_link − Δ(E_kin,links + E_pot)
    links_energy: float  # Δ(E_kin,links + E_pot)


def _trapz(y: np.ndarray, dt: float) -> np.ndarray:
    return dt * (0.5 * (y[0] + y[-1]) + y[1:-1].sum(axis=0))


def energy_balance(
    path: str,
    k: float,
    D: float,
    duration: float,
    dt: float,
    scale: float = 0.3,
    start: dict[str, float] | None = None,
    gravity: float | None = None,
) -> EnergyBalance:
    """The balance of a run with linear joints ``τ = k x + D ẋ`` (module doc)."""
    _, robot, plant, _ = _prepare(path, k, D, dt, start)
    m, d = plant.model, plant.data
    m.opt.enableflags |= mujoco.mjtEnableBit.mjENBL_ENERGY
    if gravity is not None:
        m.opt.gravity[:] = (0.0, 0.0, -gravity)
    acts = _actuator_ids(m, robot)
    th_q, th_d = robot.addresses("motor"), robot.dofs("motor")
    x_q, x_d = robot.addresses("torsion"), robot.dofs("torsion")
    J = np.array([j.armature for j in robot.joints])
    B = m.dof_damping[th_d]
    n = round(duration / dt)
    keys = ("u", "theta", "th_dot", "x", "x_dot", "q_dot")
    rows = {key: np.empty((n + 1, len(J))) for key in keys}
    e_links = np.empty(n + 1)
    tau = np.empty((n + 1, len(J)))
    with plant.callback_installed():
        plant.forward()
        plant.refresh()
        for i in range(n + 1):
            u = test_commands(m, acts, d.time, scale)
            d.ctrl[acts] = u
            mujoco.mj_forward(m, d)  # actuator force and energies at this state
            thd = d.qvel[th_d].copy()
            rows["u"][i] = d.qfrc_actuator[th_d]
            rows["theta"][i] = d.qpos[th_q]
            rows["th_dot"][i] = thd
            rows["x"][i] = d.qpos[x_q]
            rows["x_dot"][i] = d.qvel[x_d]
            rows["q_dot"][i] = thd - d.qvel[x_d]
            tau[i] = k * d.qpos[x_q] + D * d.qvel[x_d]
            e_links[i] = d.energy[1] - 0.5 * np.sum(J * thd**2) + d.energy[0]
            if i < n:
                plant.step()
    if not np.all(np.isfinite(e_links)):
        raise FloatingPointError(f"{path}: non-finite state in the energy run")
    # The command is held over each step: the work in is exact as Σ u_i (θ_{i+1} − θ_i).
    work_in = np.sum(rows["u"][:-1] * np.diff(rows["theta"], axis=0), axis=0)
    rotor = 0.5 * J * (rows["th_dot"][-1] ** 2 - rows["th_dot"][0] ** 2)
    friction = _trapz(B * rows["th_dot"] ** 2, dt)
    elastic = 0.5 * k * (rows["x"][-1] ** 2 - rows["x"][0] ** 2)
    damping = _trapz(D * rows["x_dot"] ** 2, dt)
    to_links = _trapz(tau * rows["q_dot"], dt)
    residual = work_in - (rotor + friction + elastic + damping + to_links)
    links = float(e_links[-1] - e_links[0])
    return EnergyBalance(
        robot.names, work_in, rotor, friction, elastic, damping, to_links, residual,
        float(to_links.sum() - links), links,
    )  # fmt: skip


def main() -> None:  # pragma: no cover - a report, run by hand
    bent = {
        "thigh_joint": -0.4, "leg_joint": -0.5, "foot_joint": 0.2,
        "thigh_left_joint": -0.3, "leg_left_joint": -0.6, "foot_left_joint": -0.2,
    }  # fmt: skip
    # walker2d: the energy run stays in the air and ends before a joint reaches its limit
    # (limit and contact forces act on the links and are not in the balance)
    for name, start, air, scale, duration, energy_time in (
        ("pusher.xml", {"r_elbow_flex_joint": -0.8, "r_wrist_flex_joint": -0.5}, None, 0.3, 0.05,
         0.2),
        ("walker2d_v5.xml", bent, {**bent, "rootz": 2.0}, 0.05, 0.05, 0.05),
    ):  # fmt: skip
        path = gymnasium_model(name)
        print(f"{name}: max |q_flex − q_rigid| over {duration} s vs k")
        for k in (1e4, 1e5, 1e6, 1e7, 1e8):
            c = rigid_convergence(path, k, duration, scale, start)
            print(f"  k={k:8.0e}  dt={c.dt:8.2e}  error={c.max_error:.3e} rad ({c.worst_joint})")
        for dt in (2e-5, 1e-5):
            e = energy_balance(path, 1e4, 1.0, energy_time, dt, scale, air or start)
            rel = np.max(np.abs(e.residual)) / np.max(np.abs(e.work_in))
            print(
                f"  energy dt={dt:.0e}: max |residual| per joint {np.max(np.abs(e.residual)):.3e} J"
                f" (rel {rel:.2e}); links {e.links_residual:.3e} J of {e.links_energy:.3e} J"
            )


if __name__ == "__main__":  # pragma: no cover
    main()

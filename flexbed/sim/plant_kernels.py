"""The plant's own arithmetic and step order, written once for both backends.

Plain functions in the numba-compatible subset of Python (as :mod:`hysteresis.kernels`):
:class:`~flexbed.sim.plant.Plant` and :class:`~flexbed.sim.simulation.ClosedLoop` call them on
numpy arrays, and :mod:`flexbed.sim.compiled` jit-compiles the very same functions, so the
compiled loop restates no formula and no order of the Python plant.

* the passive force of a compliant joint, ``qfrc[x_j] −= τ_j``, and of a generalized force,
  ``qfrc[x] += gain · φ(q, q̇)``;
* the recorded joint torque, ``τ_j = −qfrc_passive[x_j]`` (the passive force is the only one
  on a torsion dof);
* one accepted step (:data:`STEP_RK4`, :data:`STEP_OTHER`): which MuJoCo calls and the memory
  commit, in which order (module doc of :mod:`flexbed.sim.plant`);
* the divergence rule: MuJoCo counted one of the bad-state warnings during the step.

Nothing here reads a MuJoCo constant: the warning indices and the stage reach the compiled
code at run time, through its wiring table.
"""

from __future__ import annotations

__all__ = [
    "CHECK_ACC",
    "COMMIT",
    "FORWARD_SKIP_VEL",
    "HOLD_SPEED",
    "RUNGE_KUTTA_4",
    "STEP1",
    "STEP2",
    "STEP_OTHER",
    "STEP_RK4",
    "add_generalized_force",
    "diverged",
    "joint_torques",
    "subtract_joint_torque",
]

# The operations of one accepted step.
FORWARD_SKIP_VEL = 0  # mj_forwardSkip(m, d, mjSTAGE_VEL, 0)
CHECK_ACC = 1  # mj_checkAcc(m, d)
RUNGE_KUTTA_4 = 2  # mj_RungeKutta(m, d, 4)
STEP2 = 3  # mj_step2(m, d)
COMMIT = 4  # every memory advanced once (Plant.commit)
STEP1 = 5  # mj_step1(m, d): sensors and passive forces at t + dt
HOLD_SPEED = 6  # each electric drive's rotor speed, held over the step (Plant.hold_speed)

#: RK4: ``mj_step`` minus the checks and position/velocity stages ``mj_step1`` already did at
#: this state (same bits, one passive-force evaluation fewer), the commit, then ``mj_step1``.
#: Both start by holding the drives' rotor speeds (for the electrics, :mod:`.drive_kernels`).
STEP_RK4 = (HOLD_SPEED, FORWARD_SKIP_VEL, CHECK_ACC, RUNGE_KUTTA_4, COMMIT, STEP1)
#: Euler and the implicit integrators: ``mj_step2``, the commit, then ``mj_step1``.
STEP_OTHER = (HOLD_SPEED, STEP2, COMMIT, STEP1)


def subtract_joint_torque(qfrc, dadr, tau):
    """``qfrc[x_j] −= τ_j``: the joint torque loads the torsion dof against its motion."""
    qfrc[dadr] -= tau


def add_generalized_force(qfrc, dadr, gain, phi):
    """``qfrc[x] += gain · φ``."""
    qfrc[dadr] += gain * phi


def joint_torques(qfrc, dofs, out):
    """``out[j] = τ_j = −qfrc_passive[dofs[j]]`` for every compliant joint ``j``."""
    for j in range(len(dofs)):
        out[j] = -qfrc[dofs[j]]


def diverged(numbers, stride, bad):
    """True if MuJoCo counted a warning of ``bad`` (its indices) during the step: ``numbers``
    holds the warning counters ``stride`` entries apart."""
    for i in bad:
        if numbers[i * stride]:
            return True
    return False

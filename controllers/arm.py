"""Decentralised PD + virtual torsion sensor (VTS) for an N-joint flexible arm.

Each joint ``j`` runs the single-joint law of :mod:`controllers.vts` on its own motor-side
signals (θ_j, θ̇_j, u_j), with a model-based feed-forward read from a precomputed table:

    u_j = u_ff,j(t) + Kp_j (θ_r,j(t) − θ_j + s_j (x̂_j − x_ff,j(t))) + Kd_j (θ̇_r,j(t) − θ̇_j)

* ``u_ff`` – rigid-arm inverse dynamics along the link reference q_r(t) (gravity at the target
  for regulation), computed outside the controller (MuJoCo's ``mj_inverse`` on a rigid copy);
* ``θ_r = q_r + x_ff`` with ``x_ff = h⁻¹(τ_ff)`` the model's static torsion under the
  feed-forward joint torque (``x_ff = 0`` if the table carries no deflection compensation);
* ``x̂_j`` – the torsion from the selected source: ``none`` (s_j = 0), ``vts`` (x̃ = h⁻¹(r) from
  the momentum observer, eqs. 8–11) or ``encoder`` (θ_j − q_j from a link encoder).

With torsion feedback the position term is ``Kp (q_r − (θ − x̂))``: PD on the *estimated link*
angle, so ``x_ff`` cancels and only its derivative enters through θ̇_r. With ``x_ff = 0`` and
q̇_r = 0 the law is the paper's eq. (12) per joint. Only joints with the ``encoder`` source
declare their link sensor, so a ``vts`` joint cannot read it.

The observer of joint j models the motor as ``J_j θ̈_j = u_j − τ_j − B_j θ̇_j``; the inertial
coupling of a rotor carried by an upstream link is neglected (decentralised design).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from hysteresis import Polynomial, require
from hysteresis.layout import pack, record

from . import kernels as K
from .base import Controller, ControlStep
from .vts import TorsionInverse, TorsionSource, VTSObserver

__all__ = ["ArmController", "JointServo", "ReferenceTable"]


@dataclass(frozen=True)
class JointServo:
    """One joint's gains, observer, torsion inverse and feedback source.

    ``r0`` is the observer's initial torque estimate (the joint torque of a pose the arm has
    been holding; 0 for the paper's r(0) = 0).
    """

    kp: float
    kd: float
    observer: VTSObserver
    inverse: TorsionInverse
    source: TorsionSource = "vts"
    r0: float = 0.0

    def __post_init__(self) -> None:
        require(self.kp >= 0 and self.kd >= 0, f"need Kp, Kd >= 0, got {self.kp}, {self.kd}")
        require(
            self.source in ("none", "vts", "encoder"),
            f"unknown torsion feedback {self.source!r}; choose none, vts or encoder",
        )
        require(np.isfinite(self.r0), f"need a finite r0, got {self.r0}")
        require(
            type(self.observer) is VTSObserver,
            f"JointServo: the arm's observer models friction as B θ̇ (VTSObserver); got "
            f"{type(self.observer).__name__}",
        )

    def initial_inverse_state(self) -> np.ndarray:
        """Inverse memory consistent with ``r0`` on a virgin stop: ``[h₀⁻¹(r0), 0]``."""
        state = self.inverse.initial_state()
        if self.inverse.state_size:
            state[0] = float(Polynomial(self.inverse.k, self.inverse.p).inverse(self.r0))
        return state


@dataclass(frozen=True, eq=False)
class ReferenceTable:
    """Feed-forward and motor references on the control grid, rows ``n`` at ``t_n = n·period``.

    Arrays have shape ``(n_rows, n_joints)``; past the last row the last row holds.
    """

    period: float
    u_ff: np.ndarray
    theta_ref: np.ndarray
    theta_dot_ref: np.ndarray
    x_ff: np.ndarray

    def __post_init__(self) -> None:
        require(self.period > 0, f"need a table period > 0, got {self.period}")
        shape = np.shape(self.u_ff)
        require(len(shape) == 2 and shape[0] >= 1, f"need u_ff of shape (n, N), got {shape}")
        for name in ("theta_ref", "theta_dot_ref", "x_ff"):
            arr = getattr(self, name)
            require(np.shape(arr) == shape, f"{name} has shape {np.shape(arr)}, need {shape}")
            require(bool(np.all(np.isfinite(arr))), f"{name} has non-finite entries")
        require(bool(np.all(np.isfinite(self.u_ff))), "u_ff has non-finite entries")

    @property
    def n_joints(self) -> int:
        return int(np.shape(self.u_ff)[1])

    def row(self, t: float) -> int:
        return K.table_row(self.period, len(self.u_ff), t)

    def kernel_table(self) -> np.ndarray:
        """Rows ``n``, columns ``(u_ff, θ_r, θ̇_r, x_ff)`` of joint 0, then of joint 1, …"""
        cols = [self.u_ff, self.theta_ref, self.theta_dot_ref, self.x_ff]
        out = np.empty((len(self.u_ff), 4 * self.n_joints))
        for j in range(self.n_joints):
            for c, arr in enumerate(cols):
                out[:, 4 * j + c] = np.asarray(arr, dtype=float)[:, j]
        return out

    @classmethod
    def constant(
        cls,
        period: float,
        u_ff: Sequence[float],
        theta_ref: Sequence[float],
        x_ff: Sequence[float] | None = None,
    ) -> ReferenceTable:
        """A one-row table (regulation): constant feed-forward and reference."""
        n = len(u_ff)
        x = np.zeros(n) if x_ff is None else np.asarray(x_ff, float)
        return cls(
            period,
            np.asarray([u_ff], float),
            np.asarray([theta_ref], float),
            np.zeros((1, n)),
            x[None, :],
        )


@dataclass(frozen=True, eq=False)
class ArmController(Controller):
    """Per-joint PD + torsion feedback with a tabulated feed-forward (see module doc).

    Sensors per joint j (1-based): ``motor_angle_j``, ``motor_velocity_j``, ``motor_torque_j``
    (+ ``link_angle_j`` for the encoder source). Actuators ``motor_j``. ``names`` (optional)
    replaces the suffix ``j`` by joint names, ``actuator_names`` the actuators. State:
    ``[started, (r_j, θ̇⁻_j, inverse memory_j…) for each j]``. Internals ``r_j, x_hat_j, e_j``.
    """

    joints: tuple[JointServo, ...]
    table: ReferenceTable
    names: tuple[str, ...] = ()
    actuator_names: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        require(len(self.joints) >= 1, "ArmController: need at least one joint")
        require(
            self.table.n_joints == len(self.joints),
            f"table has {self.table.n_joints} joints, controller {len(self.joints)}",
        )
        for field_name in ("names", "actuator_names"):
            given = getattr(self, field_name)
            require(
                not given or len(given) == len(self.joints),
                f"ArmController: {field_name} has {len(given)} entries, joints {len(self.joints)}",
            )
        sizes = [2 + s.inverse.state_size for s in self.joints]
        starts = np.concatenate([[1], 1 + np.cumsum(sizes)[:-1]]).astype(int)
        cols, j0 = [], 0
        for s in self.joints:
            cols.append(j0)
            j0 += 4 if s.source == "encoder" else 3
        object.__setattr__(self, "_state_at", tuple(int(i) for i in starts))
        object.__setattr__(self, "_y_at", tuple(cols))
        par = record(
            K.ARM_HEADER_LAYOUT, n_joints=len(self.joints), period=self.table.period,
            n_rows=len(self.table.u_ff),
        )  # fmt: skip
        for s, iy, ix in zip(self.joints, cols, starts, strict=True):
            par += [*pack(s), *record(K.ARM_JOINT_TAIL, sensor_at=iy, state_at=ix)]
        object.__setattr__(self, "params_vector", tuple(par))
        object.__setattr__(self, "table_matrix", self.table.kernel_table())

    @property
    def sensors(self) -> tuple[str, ...]:  # type: ignore[override]
        out: list[str] = []
        for j, s in zip(self._suffixes, self.joints, strict=True):
            out += [f"motor_angle_{j}", f"motor_velocity_{j}", f"motor_torque_{j}"]
            if s.source == "encoder":
                out.append(f"link_angle_{j}")
        return tuple(out)

    @property
    def actuators(self) -> tuple[str, ...]:  # type: ignore[override]
        return self.actuator_names or tuple(f"motor_{j}" for j in self._suffixes)

    @property
    def _suffixes(self) -> tuple[str, ...]:
        return self.names or tuple(str(j) for j in range(1, len(self.joints) + 1))

    @property
    def internal_names(self) -> tuple[str, ...]:  # type: ignore[override]
        return tuple(f"{name}_{j}" for j in self._suffixes for name in ("r", "x_hat", "e"))

    def initial_state(self, y0: np.ndarray) -> np.ndarray:
        parts = [np.zeros(1)]
        for s, iy in zip(self.joints, self._y_at, strict=True):
            parts.append(np.array([s.r0, y0[iy + 1]]))
            parts.append(s.initial_inverse_state())
        return np.concatenate(parts)

    def step(self, t: float, y: np.ndarray, state: np.ndarray) -> ControlStep:
        new_state = np.empty(len(state))
        u, w = np.empty(len(self.joints)), np.empty(3 * len(self.joints))
        K.arm_step(self.params_vector, self.table_matrix, t, y, state, new_state, u, w)
        return ControlStep(u, new_state, w)

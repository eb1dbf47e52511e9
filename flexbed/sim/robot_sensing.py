"""A sensing/actuation layer per joint: one :class:`~flexbed.sim.sensing.SensingLayer` each.

Joint j's layer sees only joint j's sensors (those of ``sensors[j]`` that the controller reads)
and drives only its actuator (``actuators[j]``): the existing layer, unchanged, bound to that
subset; the joints' actuators are the controller's, in the same order. Its random draws come
from its own seed, ``SeedSequence(seed, spawn_key=(1000 + j,))`` (a joint's noise does not
depend on the other joints' settings). Sensors of no joint pass through exactly. The combined
state is the joints' states one after the other.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flexbed.sim.sensing import BoundLayer, SensingLayer, SensingParams, SensorRoles

__all__ = ["PerJointSensing", "joint_seed"]


def joint_seed(seed: int, j: int) -> int:
    """Joint j's noise seed, derived from the run's seed."""
    return int(np.random.SeedSequence(seed, spawn_key=(1000 + j,)).generate_state(1)[0])


@dataclass(frozen=True)
class PerJointSensing:
    """Per joint: its layer, its sensor names and its actuator name (same order)."""

    layers: tuple[SensingLayer, ...]
    sensors: tuple[tuple[str, ...], ...]
    actuators: tuple[str, ...]

    @property
    def ideal(self) -> bool:
        return all(layer.ideal for layer in self.layers)

    @property
    def nonideal(self) -> tuple[str, ...]:
        keys: list[str] = []
        for layer in self.layers:
            keys += [k for k in layer.nonideal if k not in keys]
        return tuple(keys)

    def bind(self, sensors: tuple[str, ...], n_act: int, period: float, dt: float) -> _Bound:
        return _Bound(self, tuple(sensors), n_act, period, dt)


class _Bound:
    """The joints' bound layers wired into the controller's sensor and actuator order."""

    def __init__(
        self, owner: PerJointSensing, sensors: tuple[str, ...], n_act: int, period: float,
        dt: float,
    ) -> None:  # fmt: skip
        index = {name: i for i, name in enumerate(sensors)}
        self.n_y, self.n_act = len(sensors), n_act
        self.parts: list[tuple[np.ndarray, int, BoundLayer, slice]] = []
        start = 0
        for j, (layer, names) in enumerate(zip(owner.layers, owner.sensors, strict=True)):
            cols = np.array([index[n] for n in names if n in index], dtype=np.intp)
            bound = layer.bind(tuple(sensors[c] for c in cols), 1, period, dt)
            self.parts.append((cols, j, bound, slice(start, start + bound.state_size)))
            start += bound.state_size
        taken = {int(c) for cols, _, _, _ in self.parts for c in cols}
        rest = np.array([i for i in range(len(sensors)) if i not in taken], dtype=np.intp)
        if len(rest):  # read by the controller but of no joint: an ideal layer (pass-through)
            ideal = SensingLayer(SensingParams(), SensorRoles()).bind(
                tuple(sensors[c] for c in rest), 0, period, dt
            )
            self.parts.append((rest, -1, ideal, slice(start, start + ideal.state_size)))
            start += ideal.state_size
        self.state_size = start

    def initial_state(self, y0: np.ndarray, u0: np.ndarray) -> np.ndarray:
        return np.concatenate(
            [
                b.initial_state(y0[cols], u0[j : j + 1] if j >= 0 else u0[:0])
                for cols, j, b, _ in self.parts
            ]
            or [np.zeros(0)]
        )

    def held_measurement(self, state: np.ndarray) -> np.ndarray:
        out = np.full(self.n_y, np.nan)
        for cols, _, b, sl in self.parts:
            out[cols] = b.held_measurement(state[sl])
        return out

    def noise(self, start: int, stop: int) -> np.ndarray:
        """``(stop − start, 3 · n_joints)``: each joint's three sources, side by side."""
        return np.hstack([b.noise(start, stop) for _, j, b, _ in self.parts if j >= 0])

    def measure(
        self, y: np.ndarray, noise: np.ndarray, state: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        out = np.array(y, dtype=float)
        new = state.copy()
        for cols, j, b, sl in self.parts:
            row = noise[3 * j : 3 * j + 3] if j >= 0 else np.zeros(3)
            out[cols], new[sl] = b.measure(y[cols], row, state[sl])
        return out, new

    def actuate(
        self, command: np.ndarray | None, state: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        applied = np.empty(self.n_act)
        new = state.copy()
        for _, j, b, sl in self.parts:
            if j < 0:
                continue
            cmd = None if command is None else command[j : j + 1]
            u, new[sl] = b.actuate(cmd, state[sl])
            applied[j] = u[0]
        return applied, new

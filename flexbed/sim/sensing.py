"""The sensing and actuation layer between the plant and a controller (see docs/sensing.md).

The controller sees ``y_meas = measure(y_true)`` instead of the true sensors and its command
``u_c`` reaches the actuator as ``u_a = actuate(u_c)``. Both are explicit-state maps; the
controller classes do not know the layer exists.

**Measurement** at control update n (period T = control_every · dt, the control period of
:mod:`flexbed.sim.timing`):

* encoder angle ``θ_m = Δ · round((θ + σ_θ n_θ) / Δ)``, Δ = 2π / counts (counts = 0: no
  quantisation), σ_θ the angle noise (rad), ``n_θ`` a standard normal draw;
* velocity ``exact`` (the true sensor), ``difference``
  ``v_n = (θ_m,n − θ_m,n−1) / T`` (v_0 = 0), or ``filtered``: the difference through the
  first-order low pass ``v̂_n = a v̂_{n−1} + (1 − a) v_n``, ``a = exp(−ω_c T)``;
* torque (motor current × torque constant) ``τ_m = (1 + ε_g) τ + τ_0 + σ_τ n_τ``.

**Actuation**, every physics step k (commands arrive at the control updates):

* delay of d whole control periods (d·T = d·control_every·dt, not d physics steps): the
  target at update n is ``u_c,n−d`` (before that, the initial command);
* saturation ``u_s = clip(target, −u_max, u_max)`` (u_max = 0: none);
* rate limit ``u_r,k = u_r,k−1 + clip(u_s − u_r,k−1, −R dt, R dt)`` (R = 0: none);
* first-order lag τ_a ẋ = u_r − x (τ_a = 0: none), exact for its zero-order-held input u_r,k
  (constant over [t_k, t_k + dt)): the state at the step boundaries is the continuous response
  sampled, ``x_k+1 = u_r,k + (x_k − u_r,k) e^{−dt/τ_a}``, and the torque applied over
  [t_k, t_k + dt) is the continuous output's mean over that interval,
  ``u_a,k = u_r,k + (x_k − u_r,k) (τ_a/dt)(1 − e^{−dt/τ_a})``, so its impulse is exact.

**Random draws** are made before the loop, never inside it: noise source s (0 motor encoder,
1 link encoder, 2 torque) has its own child seed; row j (control update j) of source s is
element ``j mod B`` of ``default_rng(SeedSequence(seed, spawn_key=(s, j // B)))
.standard_normal(B)``, B = :data:`NOISE_BLOCK`. A row depends only on (seed, s, j), so a run
split into pieces, another backend, or a run with a different source switched on draws the same.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from flexbed.errors import InvalidParameterError
from flexbed.sim.kernel_support import UnsupportedBackendError
from hysteresis import require

__all__ = [
    "NOISE_BLOCK",
    "NOISE_SOURCES",
    "BoundLayer",
    "SensingLayer",
    "SensingParams",
    "SensorRoles",
    "check_backend",
    "noise_rows",
    "nonideal_keys",
]

VelocityEstimate = Literal["exact", "difference", "filtered"]
NOISE_SOURCES = ("motor_encoder", "link_encoder", "torque")
NOISE_BLOCK = 4096


@dataclass(frozen=True, kw_only=True)
class SensingParams:
    """Sensing/actuation parameters (mixed into a scenario's parameters; all ``--set``-able).

    counts_motor, counts_link: encoder counts per revolution (0 = exact angle);
    noise_motor, noise_link: Gaussian angle noise std [rad]; velocity: exact | difference |
    filtered; velocity_cutoff: ω_c of the velocity filter [rad/s]; torque_gain_error ε_g,
    torque_offset τ_0 [N m], torque_noise σ_τ [N m]: the torque (current) measurement;
    u_max [N m] (0 = none), u_rate [N m/s] (0 = none), u_lag τ_a [s] (0 = none), delay d
    [control periods]: the actuation. The defaults are the ideal layer (exact, instantaneous).
    """

    counts_motor: int = 0
    counts_link: int = 0
    noise_motor: float = 0.0
    noise_link: float = 0.0
    velocity: VelocityEstimate = "exact"
    velocity_cutoff: float = 1000.0
    torque_gain_error: float = 0.0
    torque_offset: float = 0.0
    torque_noise: float = 0.0
    u_max: float = 0.0
    u_rate: float = 0.0
    u_lag: float = 0.0
    delay: int = 0

    def validate_sensing(self) -> None:
        """Raise :class:`InvalidParameterError` naming the first bad field."""
        for key in ("counts_motor", "counts_link", "delay"):
            value = getattr(self, key)
            require(value >= 0, f"need {key} >= 0 (0 = ideal), got {key}={value}")
        for key in ("noise_motor", "noise_link", "torque_noise", "u_max", "u_rate", "u_lag"):
            value = getattr(self, key)
            require(
                math.isfinite(value) and value >= 0, f"need {key} >= 0 (0 = ideal), got {value}"
            )
        require(
            math.isfinite(self.velocity_cutoff) and self.velocity_cutoff > 0,
            f"need velocity_cutoff > 0 rad/s, got {self.velocity_cutoff}",
        )
        require(
            self.velocity in ("exact", "difference", "filtered"),
            f"unknown velocity estimate {self.velocity!r}; choose exact, difference or filtered",
        )
        require(
            math.isfinite(self.torque_gain_error) and self.torque_gain_error > -1,
            f"need torque_gain_error > -1, got {self.torque_gain_error}",
        )
        require(math.isfinite(self.torque_offset), "need a finite torque_offset")


_SENSING_DEFAULTS = {f.name: f.default for f in dataclasses.fields(SensingParams)}


def nonideal_keys(params: SensingParams) -> tuple[str, ...]:
    """The sensing/actuation fields of ``params`` that differ from the ideal defaults."""
    keys = []
    for name, default in _SENSING_DEFAULTS.items():
        if name == "velocity_cutoff" and params.velocity != "filtered":
            continue
        if getattr(params, name) != default:
            keys.append(name)
    return tuple(keys)


@dataclass(frozen=True)
class SensorRoles:
    """What the layer treats each controller sensor as, by sensor name.

    ``encoders``: (sensor, "motor" | "link"); ``velocities``: (velocity sensor, the encoder
    angle sensor it is estimated from); ``torques``: current-measured torque sensors.
    """

    encoders: tuple[tuple[str, str], ...] = ()
    velocities: tuple[tuple[str, str], ...] = ()
    torques: tuple[str, ...] = ()


def noise_rows(seed: int, source: int, start: int, stop: int) -> np.ndarray:
    """Standard normal draws of noise ``source`` for control updates ``start..stop-1``."""
    out = np.empty(max(0, stop - start))
    j = start
    while j < stop:
        block = j // NOISE_BLOCK
        rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(source, block)))
        draws = rng.standard_normal(NOISE_BLOCK)
        lo = j - block * NOISE_BLOCK
        n = min(NOISE_BLOCK - lo, stop - j)
        out[j - start : j - start + n] = draws[lo : lo + n]
        j += n
    return out


@dataclass(frozen=True)
class SensingLayer:
    """The layer of one run: its parameters, the scenario's sensor roles and the run's seed."""

    params: SensingParams
    roles: SensorRoles
    seed: int = 0
    #: Further non-ideal plant keys (e.g. motor friction) that only backend=python models.
    plant_keys: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        p = self.params
        noisy = p.noise_motor or p.noise_link or p.torque_noise
        if noisy and self.seed < 0:
            raise InvalidParameterError(f"noise draws need a seed >= 0, got --seed {self.seed}")

    @property
    def layer_keys(self) -> tuple[str, ...]:
        """The layer's own fields that differ from the ideal defaults."""
        return nonideal_keys(self.params)

    @property
    def nonideal(self) -> tuple[str, ...]:
        """Every non-ideal key of the run, the layer's and the plant's (e.g. motor friction):
        what only backend=python models."""
        return self.layer_keys + self.plant_keys

    @property
    def ideal(self) -> bool:
        """The layer itself is the identity (no :attr:`layer_keys`): the loop skips it."""
        return not self.layer_keys

    def bind(self, sensors: tuple[str, ...], n_act: int, period: float, dt: float) -> BoundLayer:
        return BoundLayer(self, tuple(sensors), n_act, period, dt)


class BoundLayer:
    """The layer wired to a controller's sensor order and actuator count.

    State vector: ``[velocity estimators (θ_m⁻, v̂⁻, started) …, held y_meas …,
    delay buffer (d × n_act), target, u_r, x]``, x the lag's state at the next step boundary
    (u_a itself without a lag).
    """

    def __init__(
        self, layer: SensingLayer, sensors: tuple[str, ...], n_act: int, period: float, dt: float
    ) -> None:
        p = layer.params
        self.layer, self.sensors, self.n_act, self.period, self.dt = (
            layer, sensors, n_act, period, dt
        )  # fmt: skip
        index = {name: i for i, name in enumerate(sensors)}
        source_of = {"motor": 0, "link": 1}
        counts = {"motor": p.counts_motor, "link": p.counts_link}
        noise = {"motor": p.noise_motor, "link": p.noise_link}
        # (column, quantum Δ or 0, noise std, source id)
        self.encoders = tuple(
            (index[s], 2 * math.pi / counts[side] if counts[side] else 0.0, noise[side],
             source_of[side])
            for s, side in layer.roles.encoders
            if s in index
        )  # fmt: skip
        self.velocities: tuple[tuple[int, int], ...] = ()
        if p.velocity != "exact":
            vel = []
            for v, angle in layer.roles.velocities:
                if v not in index:
                    continue
                if angle not in index:
                    raise InvalidParameterError(
                        f"velocity={p.velocity} estimates '{v}' from '{angle}', which the "
                        "controller does not read; use velocity=exact"
                    )
                vel.append((index[v], index[angle]))
            self.velocities = tuple(vel)
        self.torques = tuple(index[s] for s in layer.roles.torques if s in index)
        self.filter_a = math.exp(-p.velocity_cutoff * period) if p.velocity == "filtered" else 0.0
        # the lag's exact discretisation (ZOH input): decay e^{−h} and interval mean
        # (1 − e^{−h})/h of the response, h = dt/τ_a (expm1: no cancellation for small h)
        h = dt / p.u_lag if p.u_lag > 0 else 0.0
        self.lag_decay = math.exp(-h) if h else 0.0
        self.lag_mean = -math.expm1(-h) / h if h else 0.0
        self.sources = tuple(
            s for s, std in ((0, p.noise_motor), (1, p.noise_link), (2, p.torque_noise)) if std
        )
        n_vel, n_y, d = len(self.velocities), len(sensors), p.delay
        self._y = slice(3 * n_vel, 3 * n_vel + n_y)
        a0 = self._y.stop
        self._buf = slice(a0, a0 + d * n_act)
        self._target = slice(self._buf.stop, self._buf.stop + n_act)
        self._ur = slice(self._target.stop, self._target.stop + n_act)
        self._ua = slice(self._ur.stop, self._ur.stop + n_act)
        self.state_size = self._ua.stop

    # -- state ----------------------------------------------------------------------------------
    def initial_state(self, y0: np.ndarray, u0: np.ndarray) -> np.ndarray:
        """Estimators not started, held measurement ``y0``, every actuator stage at ``u0``."""
        s = np.zeros(self.state_size)
        s[self._y] = y0
        d = self.layer.params.delay
        s[self._buf] = np.tile(u0, d)
        s[self._target] = s[self._ur] = s[self._ua] = u0
        return s

    def held_measurement(self, state: np.ndarray) -> np.ndarray:
        return state[self._y]

    # -- draws ----------------------------------------------------------------------------------
    def noise(self, start: int, stop: int) -> np.ndarray:
        """``(stop − start, 3)`` standard normal rows for control updates start..stop-1
        (columns: :data:`NOISE_SOURCES`; zero for sources that are off)."""
        out = np.zeros((max(0, stop - start), len(NOISE_SOURCES)))
        for s in self.sources:
            out[:, s] = noise_rows(self.layer.seed, s, start, stop)
        return out

    # -- the maps -------------------------------------------------------------------------------
    def measure(
        self, y: np.ndarray, noise: np.ndarray, state: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """``(y_meas, new state)`` from the true sensors ``y`` and this update's noise row."""
        p = self.layer.params
        out = np.array(y, dtype=float)
        for col, quantum, std, src in self.encoders:
            value = out[col] + std * noise[src] if std else out[col]
            out[col] = quantum * round(value / quantum) if quantum else value
        new = state.copy()
        for i, (vcol, acol) in enumerate(self.velocities):
            prev, vhat, started = state[3 * i], state[3 * i + 1], state[3 * i + 2]
            v = (out[acol] - prev) / self.period if started else 0.0
            if p.velocity == "filtered":
                v = self.filter_a * vhat + (1.0 - self.filter_a) * v if started else 0.0
            out[vcol] = v
            new[3 * i], new[3 * i + 1], new[3 * i + 2] = out[acol], v, 1.0
        for col in self.torques:
            out[col] = (1.0 + p.torque_gain_error) * out[col] + p.torque_offset
            if p.torque_noise:
                out[col] += p.torque_noise * noise[2]
        new[self._y] = out
        return out, new

    def actuate(
        self, command: np.ndarray | None, state: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """``(u_a, new state)`` for one physics step; ``command`` is the controller's new
        command at a control update, ``None`` between updates (the target is held)."""
        p = self.layer.params
        new = state.copy()
        if command is not None:
            if p.delay:
                buf = state[self._buf].reshape(p.delay, self.n_act)
                new[self._target] = buf[0]
                new[self._buf] = np.concatenate([buf[1:].ravel(), command])
            else:
                new[self._target] = command
        target = new[self._target]
        if p.u_max:
            target = np.clip(target, -p.u_max, p.u_max)
        u_r = state[self._ur]
        if p.u_rate:
            step = p.u_rate * self.dt
            u_r = u_r + np.clip(target - u_r, -step, step)
        else:
            u_r = target
        if p.u_lag:
            x = state[self._ua] - u_r  # the lag state at t_k, relative to its held input
            u_a = u_r + self.lag_mean * x
            new[self._ur], new[self._ua] = u_r, u_r + self.lag_decay * x
        else:
            u_a = u_r
            new[self._ur], new[self._ua] = u_r, u_r
        return np.array(u_a, dtype=float), new


def check_backend(loop, backend: str) -> str:
    """The backend to run ``loop`` on. Only ``python`` models a non-ideal layer: ``compiled``
    is refused before the run (one line); any other choice (e.g. ``auto``) becomes ``python``."""
    layer = getattr(loop, "sensing", None)
    if backend == "python" or layer is None or not layer.nonideal:
        return backend
    if backend != "compiled":
        return "python"
    raise UnsupportedBackendError(
        "backend=compiled does not model the sensing/actuation/friction layer (non-ideal: "
        f"{', '.join(layer.nonideal)}); use backend=python"
    )

"""SMC paper, Section 5: one-link robot driven through an uncertain extended hysteresis.

Plant (eq. 11): ``ẋ1 = x2``, ``ẋ2 = −a1 x2 + a2 φ(x) − a3 sin x1 + u``, ``u = f(v)``, with
nominal ``â1 = 1/T``, ``â2 = m a``, ``â3 = m g a`` (T = 1 s, m = 1 kg, a = 3.5 m) and the MJCF
model ``mjcf/one_link`` (unit inertia, joint damping a1, gravity lever a3; the term ``a2 φ`` is
a generalized force added in ``mjcb_passive``, see :class:`ForcedPlant`). The actuator delivers
``u = f(v)`` through :class:`~flexbed.sim.plant.HystereticActuator`.

Controllers (:mod:`controllers.smc`): ``theorem31`` (default), ``lemma31``, ``classic`` (ignores
the hysteresis), ``backlash`` and ``deadzone`` (special cases, with ``hysteresis=backlash`` /
``deadzone``). The controller always uses the nominal parameters and the stated bounds; the
plant and actuator are perturbed by ``perturbation``: ``nominal``, ``random`` (uniform within
±delta_a on the a_i, ±delta_c on the c_j, ±delta_m on the m_j, drawn from ``seed``), or a named
worst-case corner ``<actuator>_<plant>`` with actuator corner ``wide`` (|c| ×1.35, m ×0.85),
``narrow`` (|c| ×0.65, m ×1.15), ``up``/``down`` (every line shifted up/down, side slopes
×0.85/×1.15, top/bottom slopes ×1.15/×0.85) and plant corner ``aplus``/``aminus`` (a_i ×1.25
/×0.75).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np

from controllers.smc import (
    DELTA_A,
    DELTA_C,
    DELTA_M,
    EPSILON,
    ETA,
    KAPPA,
    LAMBDA,
    BacklashSMC,
    ClassicSMC,
    DeadZoneSMC,
    Domain,
    HysteresisBounds,
    Lemma31SMC,
    OneLinkModel,
    Outer,
    PhiKind,
    PhiTerm,
    SlidingController,
    Theorem31SMC,
)
from flexbed.scenarios.base import Metrics, Scenario, Setup, Uncertainty
from flexbed.scenarios.metrics import (
    command_limits,
    recorded,
    saturated_fraction,
    time_to_band,
)
from flexbed.sim.models import Integrator, build_one_link, require_time_step
from flexbed.sim.plant import ForcedPlant, GeneralizedForce, HystereticActuator
from flexbed.sim.sensing import SensingLayer, SensingParams, SensorRoles
from flexbed.sim.simulation import ClosedLoop
from flexbed.sim.timing import LoopTiming
from flexbed.traces.channels import ACTUATOR_OPERATING_POINT, COMMAND_GROUP
from flexbed.traces.recording import Loop2D, Trajectory
from hysteresis import ExtendedHysteresis, Segment, require

__all__ = [
    "CORNERS",
    "SCENARIOS",
    "ForcedPlant",
    "GeneralizedForce",
    "SMCParams",
    "build_one_link",
    "build_smc",
    "smc_metrics",
]

ControllerKind = Literal["theorem31", "lemma31", "classic", "backlash", "deadzone"]
Family = Literal["extended", "backlash", "deadzone"]
Perturbation = Literal[
    "nominal",
    "random",
    "wide_aplus",
    "wide_aminus",
    "narrow_aplus",
    "narrow_aminus",
    "up_aplus",
    "up_aminus",
    "down_aplus",
    "down_aminus",
]

#: Actuator corners: ±1 per parameter (factor 1 ± δ); m_s, m_i follow m_r, m_l when free.
HYST_CORNERS: dict[str, dict[str, float]] = {
    "wide": {"m_t": -1, "m_b": -1, "m_r": -1, "m_l": -1, "c_t": 1, "c_b": 1, "c_r": 1, "c_l": 1},
    "narrow": {"m_t": 1, "m_b": 1, "m_r": 1, "m_l": 1, "c_t": -1, "c_b": -1, "c_r": -1, "c_l": -1},
    "up": {"m_t": 1, "m_b": 1, "m_r": -1, "m_l": -1, "c_t": 1, "c_b": -1, "c_r": -1, "c_l": 1},
    "down": {"m_t": -1, "m_b": -1, "m_r": 1, "m_l": 1, "c_t": -1, "c_b": 1, "c_r": 1, "c_l": -1},
}
PLANT_CORNERS: dict[str, float] = {"aplus": 1.0, "aminus": -1.0}
CORNERS: tuple[str, ...] = tuple(f"{h}_{a}" for h in HYST_CORNERS for a in PLANT_CORNERS)

_SPECIAL = {"backlash": "backlash", "deadzone": "deadzone"}


# ----------------------------------------------------------------------------- parameters
_PAPER = ExtendedHysteresis()  # default parameters = the paper's reading


@dataclass(frozen=True)
class SMCParams(SensingParams, LoopTiming):
    """Section 5 of the SMC paper; every field is a ``--set`` override.

    Controller: ``controller``, ``lambda_`` (surface slope λ), ``epsilon`` (boundary layer; 0 =
    none), ``eta`` (reaching margin), ``kappa`` (smallest Θ), ``domain`` (where a line may be
    used: ``segment`` = literal eq. 11, ``bound`` = where it bounds the characteristic).
    Plant: ``T, m, a, g`` (nominal a_i), ``plant_term`` (φ), ``lever`` (MJCF realisation),
    ``x10, x20``. ``classic_gain``: the actuator gain the ``classic`` baseline assumes
    (``u = classic_gain·v``; 1 = the actuator ignored). Actuator: ``hysteresis`` family, its
    slopes/intercepts, ``outer`` (m_s = m_r, m_i = m_l tied or perturbed freely),
    ``backlash_u_max`` (|c_t| = |c_b| for backlash).
    Uncertainty: ``delta_a, delta_m, delta_c`` and ``perturbation``. Sensing/actuation on
    ``angle``, ``velocity`` and the command v: :class:`~flexbed.sim.sensing.SensingParams`.
    """

    controller: ControllerKind = "theorem31"
    lambda_: float = LAMBDA
    epsilon: float = EPSILON
    eta: float = ETA
    kappa: float = KAPPA
    domain: Domain = "segment"
    plant_term: PhiKind = "x1cos"
    perturbation: Perturbation = "nominal"
    hysteresis: Family = "extended"
    outer: Outer = "tied"
    T: float = 1.0
    m: float = 1.0
    a: float = 3.5
    g: float = 9.81
    lever: float = 0.2
    m_r: float = _PAPER.m_r  # the paper's characteristic (hysteresis.ExtendedHysteresis)
    m_l: float = _PAPER.m_l
    m_t: float = _PAPER.m_t
    m_b: float = _PAPER.m_b
    c_t: float = _PAPER.c_t
    c_r: float = _PAPER.c_r
    c_b: float = _PAPER.c_b
    c_l: float = _PAPER.c_l
    backlash_u_max: float = 1000.0
    classic_gain: float = 1.0
    delta_a: float = DELTA_A
    delta_m: float = DELTA_M
    delta_c: float = DELTA_C
    x10: float = 1.0
    x20: float = 0.0
    dt: float = 1e-3
    integrator: Integrator = "rk4"
    control_every: int = 1
    duration: float = 5.0

    def __post_init__(self) -> None:
        require(
            math.isfinite(self.duration) and self.duration > 0,
            f"need duration > 0 s, got duration={self.duration}",
        )
        for key in ("T", "m", "a", "g", "lever"):
            value = getattr(self, key)
            require(math.isfinite(value) and value > 0, f"need {key} > 0, got {key}={value}")
        require_time_step(self.dt)
        require(self.control_every >= 1, f"need control_every >= 1, got {self.control_every}")
        require(math.isfinite(self.x10) and math.isfinite(self.x20), "need a finite initial state")
        require(
            math.isfinite(self.backlash_u_max) and self.backlash_u_max > 0,
            f"need backlash_u_max > 0, got {self.backlash_u_max}",
        )
        require(
            math.isfinite(self.classic_gain) and self.classic_gain > 0,
            f"need classic_gain > 0, got {self.classic_gain}",
        )
        require(
            math.isfinite(self.delta_a) and 0 <= self.delta_a < 1,
            f"need 0 <= delta_a < 1, got delta_a={self.delta_a}",
        )
        special = _SPECIAL.get(self.controller)
        require(
            special is None or self.hysteresis == special,
            f"controller={self.controller} needs hysteresis={special}, got {self.hysteresis}",
        )
        bounds = make_bounds(self)  # validates the hysteresis and the uncertainty box
        a3_max = (1 + self.delta_a) * self.m * self.g * self.a
        require(
            a3_max * self.lever / self.g < 1,
            f"lever={self.lever} m too long: the heaviest a3={a3_max:.6g} needs "
            f"M l² = a3 l/g < 1 (use lever < {self.g / a3_max:.4g})",
        )
        make_controller(self, bounds)
        self.validate_sensing()

    @property
    def nominal_a(self) -> tuple[float, float, float]:
        """``(â1, â2, â3) = (1/T, m a, m g a)``."""
        return 1.0 / self.T, self.m * self.a, self.m * self.g * self.a


def nominal_hysteresis(params: SMCParams) -> ExtendedHysteresis:
    if params.hysteresis == "backlash":
        return ExtendedHysteresis.backlash(
            params.m_r, params.c_r, params.c_l, u_max=params.backlash_u_max
        )
    if params.hysteresis == "deadzone":
        return ExtendedHysteresis.dead_zone(params.m_r, params.m_l, params.c_r, params.c_l)
    return ExtendedHysteresis(
        m_r=params.m_r,
        m_l=params.m_l,
        m_t=params.m_t,
        m_b=params.m_b,
        c_t=params.c_t,
        c_r=params.c_r,
        c_b=params.c_b,
        c_l=params.c_l,
    )


def make_bounds(params: SMCParams) -> HysteresisBounds:
    structure = "backlash" if params.hysteresis == "backlash" else "extended"
    return _bounds(
        nominal_hysteresis(params), params.delta_m, params.delta_c, params.outer, structure
    )


@functools.lru_cache(maxsize=64)
def _bounds(
    nominal: ExtendedHysteresis, delta_m: float, delta_c: float, outer: Outer, structure: str
) -> HysteresisBounds:
    """The uncertainty box (its worst cases visit 2^8 vertices: built once per distinct
    nominal characteristic and bounds, e.g. once for all random draws of a campaign)."""
    return HysteresisBounds(nominal, delta_m, delta_c, outer, structure)  # type: ignore[arg-type]


def make_controller(params: SMCParams, bounds: HysteresisBounds) -> SlidingController:
    a1, a2, a3 = params.nominal_a
    model = OneLinkModel(a1, a2, a3, params.plant_term, params.delta_a)
    common = dict(
        model=model,
        lam=params.lambda_,
        epsilon=params.epsilon,
        eta=params.eta,
        kappa=params.kappa,
    )
    if params.controller == "theorem31":
        return Theorem31SMC(**common, bounds=bounds, domain=params.domain)
    if params.controller == "lemma31":
        return Lemma31SMC(**common, bounds=bounds, domain=params.domain)
    if params.controller == "classic":
        return ClassicSMC(**common, gain=params.classic_gain)
    h = bounds.nominal
    r, l_ = bounds.line(Segment.RIGHT), bounds.line(Segment.LEFT)
    if params.controller == "backlash":
        return BacklashSMC(
            **common, slope=h.m_r, c_r=h.c_r, c_l=h.c_l, rho_m=r.rho_m, rho_cr=r.rho_c,
            rho_cl=l_.rho_c,
        )  # fmt: skip
    return DeadZoneSMC(
        **common, m_r=h.m_r, m_l=h.m_l, c_r=h.c_r, c_l=h.c_l, rho_mr=r.rho_m, rho_ml=l_.rho_m,
        rho_cr=r.rho_c, rho_cl=l_.rho_c,
    )  # fmt: skip


def draw_perturbation(
    params: SMCParams, bounds: HysteresisBounds, seed: int
) -> tuple[tuple[float, float, float], dict[str, float]]:
    """Factors ``(f_a1, f_a2, f_a3)`` and hysteresis factors for ``params.perturbation``."""
    names = bounds.perturbed_names
    if params.perturbation == "nominal":
        return (1.0, 1.0, 1.0), {}
    if params.perturbation == "random":
        rng = np.random.default_rng(seed)
        fa = 1.0 + params.delta_a * rng.uniform(-1.0, 1.0, 3)
        fh = 1.0 + np.array([bounds.delta(n) for n in names]) * rng.uniform(-1, 1, len(names))
        return (float(fa[0]), float(fa[1]), float(fa[2])), dict(
            zip(names, map(float, fh), strict=True)
        )
    hyst, plant = params.perturbation.split("_")
    signs = dict(HYST_CORNERS[hyst])
    signs["m_s"], signs["m_i"] = signs["m_r"], signs["m_l"]
    fa = 1.0 + PLANT_CORNERS[plant] * params.delta_a
    return (fa, fa, fa), {n: 1.0 + signs[n] * bounds.delta(n) for n in names}


# ----------------------------------------------------------------------------- metrics
OUTER = (int(Segment.OUTER_S), int(Segment.OUTER_I))
EDGES = (int(Segment.BOTTOM), int(Segment.RIGHT), int(Segment.TOP), int(Segment.LEFT))


def reached_segments(traj: Trajectory, actual: ExtendedHysteresis) -> np.ndarray:
    """Segment of the actuator's operating point after each applied command (rows 1..n)."""
    if "hysteresis/segment" in traj.values:  # derived by the recorder from the same memory
        col = traj.groups["hysteresis/segment"].index("actuator")
        return traj.values["hysteresis/segment"][1:, col].astype(int)
    mem = traj.values["hysteresis/memory"]
    names = traj.groups["hysteresis/memory"]
    cols = [names.index(f"actuator.{n}") for n in actual.memory_names]  # in memory order
    return actual.segments(mem[1:, cols])


def smc_metrics(
    traj: Trajectory,
    actual: ExtendedHysteresis,
    limits: dict[str, tuple[float, float]] | None = None,
) -> Metrics:
    """Final state, band entry, chattering and where the actuator operated (see module doc);
    the metrics that read the built-in controller's internals (``s``, ``aim``, ``sigma``) are
    None for a controller that does not record them."""
    t = traj.time
    x1 = traj.channel("plant/sensors", "angle")
    x2 = traj.channel("plant/sensors", "velocity")
    u = traj.channel("plant/sensors", "u")[1:]  # row k: applied over [t_{k-1}, t_k]
    last = t[1:] >= t[-1] - 1.0 - 1e-12
    out: Metrics = {"x1_final": float(x1[-1]), "x2_final": float(x2[-1])}
    with recorded(out, "s_final"):
        out["s_final"] = float(traj.channel("controller/internals", "s")[-1])
    out["time_to_band"] = time_to_band(t, x1, 1e-2)
    out["x1_abs_max_last_1s"] = float(np.max(np.abs(x1[1:][last])))
    keys = ("v_sign_changes_per_step", "v_reversals_per_step", "v_peak_to_peak_last_1s")
    with recorded(out, *keys):
        v = traj.channel(COMMAND_GROUP, "actuator")[:-1]  # applied commands
        n = len(v)
        sv = np.sign(v)
        out[keys[0]] = float(np.count_nonzero(sv[1:] != sv[:-1]) / max(1, n - 1))
        out[keys[1]] = float(np.count_nonzero(np.diff(np.sign(np.diff(v))) != 0) / max(1, n - 2))
        out[keys[2]] = float(np.ptp(v[last]))
    out["u_peak_to_peak_last_1s"] = float(np.ptp(u[last]))
    out["u_abs_max"] = float(np.max(np.abs(u)))
    reached = reached_segments(traj, actual)
    out["fraction_interior"] = float(np.mean(reached == int(Segment.INTERIOR)))
    out["fraction_quad_edge"] = float(np.mean(np.isin(reached, EDGES)))
    out["fraction_outer"] = float(np.mean(np.isin(reached, OUTER)))
    with recorded(out, "fraction_in_layer", "fraction_target_hit"):
        aim = traj.channel("controller/internals", "aim")[:-1].astype(int)
        sigma = traj.channel("controller/internals", "sigma")[:-1]
        definite = (np.abs(sigma) >= 1.0) & (aim >= 0)
        out["fraction_in_layer"] = float(np.mean(np.abs(sigma) < 1.0))
        out["fraction_target_hit"] = (
            float(np.mean(reached[definite] == aim[definite])) if definite.any() else None
        )
    out["saturated_fraction"] = saturated_fraction(traj, limits or {})
    return out


# ----------------------------------------------------------------------------- figures
_SEG_COLORS = {
    Segment.INTERIOR: "tab:red",
    Segment.BOTTOM: "tab:blue",
    Segment.RIGHT: "tab:cyan",
    Segment.TOP: "tab:orange",
    Segment.LEFT: "tab:brown",
    Segment.OUTER_S: "tab:green",
    Segment.OUTER_I: "tab:purple",
}


def smc_figure(
    traj: Trajectory, out_dir: Path, actual: ExtendedHysteresis, nominal: ExtendedHysteresis,
    title: str,
) -> list[Path]:  # fmt: skip
    """Fig. 3/4 panels (:func:`flexbed.traces.figures.smc_overview`)."""
    from flexbed.traces.figures import smc_overview

    return smc_overview(
        traj,
        out_dir,
        ((nominal, "--", "nominal characteristic"), (actual, "-", "actual characteristic")),
        reached_segments(traj, actual),
        [(int(seg), seg.name.lower(), color) for seg, color in _SEG_COLORS.items()],
        title,
    )


# ----------------------------------------------------------------------------- build
def make_plant(
    params: SMCParams, factors_a: tuple[float, float, float], actual: ExtendedHysteresis
) -> ForcedPlant:
    """The perturbed plant at ``(x10, x20)`` with virgin actuator memory at v = 0."""
    a1, a2, a3 = (f * a for f, a in zip(factors_a, params.nominal_a, strict=True))
    model = build_one_link(a1, a3, params.g, params.lever, params.dt, params.integrator)
    force = GeneralizedForce("hinge", a2, PhiTerm(params.plant_term))
    plant = ForcedPlant(model, (), [HystereticActuator("actuator", actual)], [force])
    plant.reset(qpos=np.array([params.x10]))
    plant.data.qvel[0] = params.x20
    return plant


def build_smc(params: SMCParams, seed: int) -> Setup:
    bounds = make_bounds(params)
    factors_a, factors_h = draw_perturbation(params, bounds, seed)
    actual = bounds.perturb(factors_h)
    plant = make_plant(params, factors_a, actual)
    ctl = make_controller(params, bounds)
    layer = SensingLayer(params, SMC_ROLES, seed)
    loop = ClosedLoop(plant, ctl, params.control_every, layer)
    a_actual = [f * a for f, a in zip(factors_a, params.nominal_a, strict=True)]

    limits = command_limits(plant.model, params)

    def metrics(traj: Trajectory) -> Metrics:
        out = smc_metrics(traj, actual, limits)
        for i, value in enumerate(a_actual, start=1):
            out[f"actual_a{i}"] = value
        for key in ("m_t", "m_b", "m_r", "m_l", "c_t", "c_b", "c_r", "c_l"):
            out[f"actual_{key}"] = float(getattr(actual, key))
        out["actual_m_s"], out["actual_m_i"] = actual.slope_s, actual.slope_i
        return out

    title = (
        f"SMC paper Fig. 3/4 panels: {params.controller}, "
        f"λ={params.lambda_:g}, ε={params.epsilon:g}, "
        f"{params.hysteresis}/{params.perturbation}, φ={params.plant_term}, domain={params.domain}"
    )
    return Setup(
        loop,
        params.duration,
        metrics,
        lambda tr, out: smc_figure(tr, out, actual, bounds.nominal, title),
        loops=SMC_LOOPS,
        targets=lambda tr: {("plant/sensors", "angle"): np.zeros(len(tr))},
    )


#: The one-link robot's sensors as the sensing layer sees them (the encoder is "motor").
SMC_ROLES = SensorRoles(encoders=(("angle", "motor"),), velocities=(("velocity", "angle"),))

SMC_LOOPS = (
    Loop2D(
        "actuator_characteristic",
        ("hysteresis/memory", ACTUATOR_OPERATING_POINT[0]),
        ("hysteresis/memory", ACTUATOR_OPERATING_POINT[1]),
        start=1,  # row 0: the virgin memory (0, 0), before the first command
    ),
    Loop2D("phase_portrait", ("plant/sensors", "angle"), ("plant/sensors", "velocity")),
)

SMC_UNCERTAINTY = Uncertainty(
    lambda seed: {"perturbation": "random"},
    {name: {"perturbation": name} for name in CORNERS},
    "a_i ±25 %, c_j ±35 %, m_j ±15 % (uniform, drawn from the run's seed); corners: "
    "actuator wide/narrow/up/down × plant aplus/aminus",
    success=lambda m: m.get("time_to_band") is not None,  # |x1| ends inside 1e-2 for good
)


SCENARIOS = (
    Scenario(
        "smc.fig3",
        "SMC paper Fig. 3: Theorem 3.1 on the one-link robot, λ = 7, boundary layer ε = 0.05",
        SMCParams(),
        build_smc,
        ("paper", "smc"),
        SMC_UNCERTAINTY,
    ),
    Scenario(
        "smc.fig4_bl",
        "SMC paper Fig. 4: Theorem 3.1, λ = 5, with boundary layer ε = 0.05",
        SMCParams(lambda_=5.0, epsilon=0.05),
        build_smc,
        ("paper", "smc"),
        SMC_UNCERTAINTY,
    ),
    Scenario(
        "smc.fig4_nobl",
        "SMC paper Fig. 4: Theorem 3.1, λ = 5, no boundary layer (pure switching)",
        SMCParams(lambda_=5.0, epsilon=0.0),
        build_smc,
        ("paper", "smc"),
        SMC_UNCERTAINTY,
    ),
)

"""The identifiable laws: parameters, bounds, how a candidate is simulated, scenario mapping.

Every prediction is computed by the library's own operators (:mod:`hysteresis`): a law here only
says which constructor its parameters feed and how its output series is read, so a formula lives
in one place. Joint laws (``linear``, ``cubic``, ``hysteretic``) map torsion ``x`` (and its rate
``ẋ``) to joint torque ``τ`` exactly as the plant does (memory virgin at the first torsion,
``τ_k = law.torque(x_k, ẋ_k, m_{k−1})``); operators map input ``u`` to output ``y = H[u]`` from
the virgin state at the first input (:meth:`HysteresisOperator.simulate`).
"""

from __future__ import annotations

import inspect
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from flexbed.analysis.identify.data import IdentifyInputError, Series, turning_points
from hysteresis import (
    BoucWen,
    Dahl,
    ExtendedHysteresis,
    InvalidParameterError,
    JointTorqueLaw,
    MaxwellSlip,
    PrandtlIshlinskii,
)

__all__ = ["LAWS", "Law", "Param", "get_law"]

Method = Literal["linear", "nonlinear"]
ResolutionRule = Callable[[dict[str, float], float, bool], "tuple[str, tuple[str, ...]] | None"]
INF = math.inf


@dataclass(frozen=True)
class Param:
    """One parameter: bounds for the fit, unit (``in``/``out`` stand for the input/output
    units of operator laws), meaning, and what excitation identifies it."""

    name: str
    lower: float = -INF
    upper: float = INF
    unit: str = ""
    meaning: str = ""
    needs: str = ""


@dataclass(frozen=True)
class Law:
    """An identifiable law.

    ``params(structure)`` lists the parameters (some laws have a chosen number of elements);
    ``predict(values, series, structure)`` returns the simulated output or raises
    :class:`InvalidParameterError`; ``initial(series, structure)`` is a data-driven first guess
    of every parameter; ``held`` are parameters fixed unless ``--fix`` sets them otherwise
    (with the reason); ``scenario(values)`` gives the ``--set`` overrides of scenarios that take
    the law (``None``: no scenario does).
    """

    name: str
    description: str
    method: Method
    params: Callable[[dict[str, object]], tuple[Param, ...]]
    predict: Callable[[dict[str, float], Series, dict[str, object]], np.ndarray]
    initial: Callable[[Series, dict[str, object]], dict[str, float]]
    units: tuple[str, str] = ("", "")
    needs_rate: bool = False
    held: dict[str, tuple[float, str]] = field(default_factory=dict)
    structure: Callable[[Series, dict[str, str]], dict[str, object]] = lambda s, opts: {}
    scenario: Callable[[dict[str, float]], dict[str, str]] | None = None
    scenario_kind: str = ""
    #: The library's default parameters (a second starting point), if it has them.
    reference: dict[str, float] | None = None
    #: ``resolution(values, level, quantised)``: why an input error of ``level`` (a quantum Δ,
    #: or 2σ of noise) makes free parameters unidentifiable at ``values`` (None: it does not),
    #: and which parameters that concerns.
    resolution: ResolutionRule | None = None


def _fmt(value: float) -> str:
    return repr(float(value))


# --------------------------------------------------------------------------- joint laws (VTS)
def _joint_torque(law: JointTorqueLaw, s: Series) -> np.ndarray:
    """``τ_k = law.torque(x_k, ẋ_k, m_{k−1})``, ``m ← law.advance(x_k, m)`` (the plant's order)."""
    x = s.u
    xd = np.zeros_like(x) if s.udot is None else s.udot
    if law.state_size == 0:  # memoryless: the same call on whole arrays
        return np.asarray(law.torque(x, xd, law.initial_state(float(x[0]))), dtype=float)
    m = law.initial_state(float(x[0]))
    out = np.empty_like(x)
    torque, advance = law.torque, law.advance
    for i in range(len(x)):
        xi = float(x[i])
        out[i] = torque(xi, float(xd[i]), m)
        m = advance(xi, m)
    return out


_K = Param("k", 0.0, INF, "N m/rad", "linear torsion stiffness", "any torsion")
_P = Param("p", 0.0, INF, "N m/rad³", "cubic stiffness (eq. 34)", "torsion large enough to bend h")
_D = Param(
    "D", 0.0, INF, "N m s/rad", "joint viscous damping", "a torsion rate not in phase with x"
)
_C = Param(
    "c", 0.0, INF, "N m", "Coulomb limit of the stop element (eq. 39)",
    "the stop element slipping (|torque jump| 2c at reversals)",
)  # fmt: skip
_KS = Param(
    "k_stick", 0.0, INF, "N m/rad", "pre-sliding stiffness of the stop element",
    "samples inside the pre-sliding band 2c/k_stick after reversals",
)  # fmt: skip


def _cubic_guess(s: Series, cubic: bool = True) -> tuple[dict[str, float], np.ndarray]:
    """Unbounded least squares on the columns ``x, x³, ẋ`` (clipped into the bounds) and its
    residual."""
    cols = [s.u] + ([s.u**3] if cubic else []) + ([s.udot] if s.udot is not None else [])
    A = np.column_stack(cols)
    coef = np.linalg.lstsq(A, s.y, rcond=None)[0]
    names = ["k"] + (["p"] if cubic else []) + (["D"] if s.udot is not None else [])
    guess = dict(zip(names, map(float, coef), strict=True))
    guess["k"] = max(guess["k"], 1e-6 * _io_slope(s))
    for key in ("p", "D"):
        guess[key] = max(guess.get(key, 0.0), 0.0)
    return guess, s.y - A @ coef


def _hyst_guess(s: Series, st: dict[str, object]) -> dict[str, float]:
    """Best point of a small grid over ``(c, k_stick)`` (limits up to 1.5 × the torque range,
    pre-sliding stiffness 1–1000 × the cubic guess's k), the stop force simulated by the law's
    own stop element and ``k, p, D`` fitted linearly to the rest."""
    guess, _ = _cubic_guess(s)
    xd = np.zeros_like(s.u) if s.udot is None else s.udot
    A = np.column_stack([s.u, s.u**3, xd])
    half = 0.5 * float(np.ptp(s.y)) or 1.0
    best = (math.inf, guess | {"c": 0.1 * half, "k_stick": 1000.0 * guess["k"]})
    for c in (0.03 * half, 0.1 * half, 0.3 * half, half, 3.0 * half):
        for factor in (1.0, 10.0, 100.0, 1000.0):
            ks = factor * guess["k"]
            stop = JointTorqueLaw.hysteretic(guess["k"], 0.0, c, 0.0, ks).torsion_map.parts[1]
            rest = s.y - stop.simulate(s.u)
            coef, *_ = np.linalg.lstsq(A, rest, rcond=None)
            cost = float(np.sum((rest - A @ coef) ** 2))
            if cost < best[0]:
                k, p, D = (max(float(x), 0.0) for x in coef)
                best = (cost, {"k": k or guess["k"], "p": p, "D": D, "c": c, "k_stick": ks})
    return best[1]


def _stop_resolution(
    v: dict[str, float], level: float, quantised: bool
) -> tuple[str, tuple[str, ...]] | None:
    """The stop element goes through its whole pre-sliding band ``2c/k_stick`` within one input
    error ``level``: ``k_stick · level ≥ 2c``; the stick phases are then not resolved."""
    ks, c = v["k_stick"], v["c"]
    if ks * level < 2.0 * c:
        return None
    sym = "Δ" if quantised else "2σ"
    what = "one quantum" if quantised else "the noise band ±σ"
    band = 2.0 * c / ks if ks > 0 else math.inf
    return (
        f"k_stick·{sym} = {ks * level:.4g} N m ≥ 2c = {2.0 * c:.4g} N m at the fit: {what} "
        f"spans the stop element's whole pre-sliding band 2c/k_stick = {band:.3g} rad, so the "
        "input does not resolve the stick phases",
        ("k_stick", "c"),
    )


def _vts_overrides(law: str) -> Callable[[dict[str, float]], dict[str, str]]:
    def overrides(v: dict[str, float]) -> dict[str, str]:
        return {"law": law, **{k: _fmt(x) for k, x in v.items()}}

    return overrides


_JOINT_UNITS = ("rad", "N m")
_JOINT = "VTS joint law (scenarios joint.*, vts.*, e.g. joint.excite)"

LINEAR = Law(
    "linear", "VTS joint law τ = k x + D ẋ", "linear",
    lambda st: (_K, _D),
    lambda v, s, st: _joint_torque(JointTorqueLaw.linear(v["k"], v["D"]), s),
    lambda s, st: _cubic_guess(s, cubic=False)[0],
    _JOINT_UNITS, True, scenario=_vts_overrides("linear"), scenario_kind=_JOINT,
)  # fmt: skip
CUBIC = Law(
    "cubic", "VTS joint law (34) τ = k x + p x³ + D ẋ", "linear",
    lambda st: (_K, _P, _D),
    lambda v, s, st: _joint_torque(JointTorqueLaw.cubic(v["k"], v["p"], v["D"]), s),
    lambda s, st: _cubic_guess(s)[0],
    _JOINT_UNITS, True, scenario=_vts_overrides("cubic"), scenario_kind=_JOINT,
)  # fmt: skip
HYSTERETIC = Law(
    "hysteretic", "VTS joint law (39) τ = k x + p x³ + F + D ẋ, F a stop element (c, k_stick)",
    "nonlinear",
    lambda st: (_K, _P, _C, _D, _KS),
    lambda v, s, st: _joint_torque(
        JointTorqueLaw.hysteretic(v["k"], v["p"], v["c"], v["D"], v["k_stick"]), s
    ),
    _hyst_guess,
    _JOINT_UNITS, True, scenario=_vts_overrides("hysteretic"), scenario_kind=_JOINT,
    resolution=_stop_resolution,
)  # fmt: skip


# --------------------------------------------------------------------------- operators
def _io_slope(s: Series) -> float:
    du = s.u - s.u.mean()
    return float(abs(du @ (s.y - s.y.mean())) / max(du @ du, 1e-300)) or 1.0


def _reversal_slope(s: Series) -> float:
    """Median ``|Δy/Δu|`` over the first step after each input reversal."""
    idx = turning_points(s.u)[1:-1]
    idx = idx[idx + 1 < len(s.u)]
    du, dy = s.u[idx + 1] - s.u[idx], s.y[idx + 1] - s.y[idx]
    ok = np.abs(du) > 0
    return float(np.median(np.abs(dy[ok] / du[ok]))) if ok.any() else _io_slope(s)


_BW_DEFAULT = BoucWen()
BOUC_WEN = Law(
    "bouc_wen",
    "Bouc–Wen y = ratio·k·u + (1 − ratio)·k·z, dz = (A − (β sgn(du z) + γ)|z|^n) du",
    "nonlinear",
    lambda st: (
        Param("k", 0.0, INF, "out/in", "stiffness"),
        Param("ratio", 0.0, 1.0, "1", "post-yield stiffness ratio α"),
        Param("beta", 0.0, INF, "in^-n", "loop shape β (β ≥ |γ|)"),
        Param("gamma", -INF, INF, "in^-n", "loop shape γ"),
        Param("n", 0.05, 20.0, "1", "sharpness exponent", "loops that reach the yield plateau"),
    ),
    lambda v, s, st: BoucWen(
        v["k"], v["ratio"], v["A"], v["beta"], v["gamma"], v["n"], v["max_substep"]
    ).simulate(s.u),
    lambda s, st: {
        "k": _reversal_slope(s),
        "ratio": 0.3,
        "n": 1.0,
        "beta": 0.75 / (0.25 * np.ptp(s.u) or 1.0),
        "gamma": 0.25 / (0.25 * np.ptp(s.u) or 1.0),
    },
    held={
        "A": (
            _BW_DEFAULT.A,
            "the model is invariant under z → λz (A, β, γ, k(1 − ratio) scale "
            "together), so A is held",
        ),
        "max_substep": (_BW_DEFAULT.max_substep, "RK4 sub-step for n ≠ 1 (a numerical setting)"),
    },
    reference={k: float(getattr(_BW_DEFAULT, k)) for k in ("k", "ratio", "beta", "gamma", "n")},
)

DAHL = Law(
    "dahl",
    "Dahl dF/dx = σ (1 − (F/F_c) sgn ẋ)^α",
    "nonlinear",
    lambda st: (
        Param("sigma", 0.0, INF, "out/in", "rest (pre-sliding) stiffness σ"),
        Param("fc", 0.0, INF, "out", "Coulomb force F_c", "motion long enough to approach F_c"),
        Param("alpha", 0.05, 20.0, "1", "shape exponent α"),
    ),
    lambda v, s, st: Dahl(v["sigma"], v["fc"], v["alpha"]).simulate(s.u),
    lambda s, st: {
        "sigma": _reversal_slope(s),
        "fc": 1.05 * float(np.max(np.abs(s.y))) or 1.0,
        "alpha": 1.0,
    },
)


def _pi_structure(s: Series, opts: dict[str, str]) -> dict[str, object]:
    if "radii" in opts:
        try:
            radii = tuple(float(r) for r in opts["radii"].split(","))
        except ValueError:
            raise IdentifyInputError(
                f"bad radii={opts['radii']!r}; give comma-separated numbers, e.g. radii=0,0.1,0.2"
            ) from None
    else:
        plays = _count(opts, "plays", 8)
        r_max = _number(opts, "r_max", 0.4 * float(np.ptp(s.u)) * (plays - 1) / plays)
        radii = tuple(float(r) for r in np.linspace(0.0, r_max, plays))
    try:
        PrandtlIshlinskii(radii, (0.0,) * len(radii))
    except InvalidParameterError as exc:
        raise IdentifyInputError(str(exc)) from None
    return {"radii": radii}


def _count(opts: dict[str, str], key: str, default: int) -> int:
    try:
        n = int(opts.get(key, default))
    except ValueError:
        raise IdentifyInputError(f"bad {key}={opts[key]!r}; expected an integer") from None
    if n < 1:
        raise IdentifyInputError(f"need {key} >= 1, got {n}")
    return n


def _number(opts: dict[str, str], key: str, default: float) -> float:
    try:
        x = float(opts.get(key, default))
    except ValueError:
        raise IdentifyInputError(f"bad {key}={opts[key]!r}; expected a number") from None
    if not math.isfinite(x) or x <= 0:
        raise IdentifyInputError(f"need {key} > 0, got {x}")
    return x


def _pi_params(st: dict[str, object]) -> tuple[Param, ...]:
    radii = st["radii"]
    return tuple(
        Param(f"w{i}", 0.0, INF, "out/in", f"weight of the play of radius r{i}={r:.6g}",
              f"input travel beyond 2·r{i} = {2 * r:.6g} after a reversal")
        for i, r in enumerate(radii)  # type: ignore[arg-type]
    )  # fmt: skip


def _pi_weights(v: dict[str, float], n: int) -> tuple[float, ...]:
    return tuple(v[f"w{i}"] for i in range(n))


PRANDTL_ISHLINSKII = Law(
    "prandtl_ishlinskii", "Prandtl–Ishlinskii y = Σ w_i play_{r_i}[u] (radii fixed: plays, "
    "r_max or radii)", "linear",
    _pi_params,
    lambda v, s, st: PrandtlIshlinskii(
        st["radii"], _pi_weights(v, len(st["radii"]))  # type: ignore[arg-type]
    ).simulate(s.u),
    lambda s, st: {f"w{i}": 0.0 for i in range(len(st["radii"]))},  # type: ignore[arg-type]
    structure=_pi_structure,
)  # fmt: skip


def _ms_structure(s: Series, opts: dict[str, str]) -> dict[str, object]:
    return {"elements": _count(opts, "elements", 2)}


def _ms_params(st: dict[str, object]) -> tuple[Param, ...]:
    n = int(st["elements"])  # type: ignore[arg-type]
    out = [Param("k0", 0.0, INF, "out/in", "parallel linear stiffness k_0")]
    for i in range(1, n + 1):
        out.append(Param(f"k{i}", 0.0, INF, "out/in", f"stiffness of elasto-slide element {i}"))
        out.append(Param(
            f"f{i}", 0.0, INF, "out", f"break-away force of element {i}",
            f"input travel beyond 2 f{i}/k{i} after a reversal (element {i} slipping)",
        ))  # fmt: skip
    return tuple(out)


def _ms_build(v: dict[str, float], st: dict[str, object]) -> MaxwellSlip:
    n = int(st["elements"])  # type: ignore[arg-type]
    k = tuple(v[f"k{i}"] for i in range(1, n + 1))
    f = tuple(v[f"f{i}"] for i in range(1, n + 1))
    return MaxwellSlip(k, f, v["k0"])


def _ms_initial(s: Series, st: dict[str, object]) -> dict[str, float]:
    """Slip displacements spread over the input travel; stiffness from a linear fit on them."""
    n = int(st["elements"])  # type: ignore[arg-type]
    travel = float(np.ptp(s.u)) or 1.0
    slips = travel * np.geomspace(0.02, 0.3, n)
    cols = [s.u] + [MaxwellSlip.from_breakaway((1.0,), (float(d),)).simulate(s.u) for d in slips]
    from scipy.optimize import nnls

    coef = nnls(np.column_stack(cols), s.y)[0]
    top = float(coef.max()) or _io_slope(s)
    out = {"k0": float(coef[0])}
    for i, d in enumerate(slips, start=1):
        ki = float(coef[i]) if coef[i] > 1e-3 * top else 0.1 * top
        out[f"k{i}"], out[f"f{i}"] = ki, ki * float(d)
    return out


MAXWELL_SLIP = Law(
    "maxwell_slip", "Maxwell-slip y = k_0 u + Σ stop_{k_i, f_i}[u] (elements: count)",
    "nonlinear",
    _ms_params,
    lambda v, s, st: _ms_build(v, st).simulate(s.u),
    _ms_initial,
    structure=_ms_structure,
)  # fmt: skip


# --------------------------------------------------------------------------- extended (SMC)
_EXT_DEFAULT = ExtendedHysteresis()
_SMC = "SMC actuator (scenarios smc.*)"
#: The SMC one-link actuator: a dimensionless command v delivering a torque u (unit inertia).
_SMC_UNITS = ("1", "N m")
_EXT_PARAMS = (
    Param("m_r", 0.0, INF, "out/in", "right line slope", "rising input on the right line"),
    Param("m_l", 0.0, INF, "out/in", "left line slope", "falling input on the left line"),
    Param("m_t", 0.0, INF, "out/in", "top line slope", "falling input inside or on top"),
    Param("m_b", 0.0, INF, "out/in", "bottom line slope", "rising input inside or on the bottom"),
    Param("c_t", -INF, INF, "out", "top line u-intercept", "falling input on the top line"),
    Param("c_r", -INF, INF, "in", "right line v-intercept", "rising input on the right line"),
    Param("c_b", -INF, INF, "out", "bottom line u-intercept", "rising input on the bottom line"),
    Param("c_l", -INF, INF, "in", "left line v-intercept", "falling input on the left line"),
)


def _slopes(s: Series) -> tuple[np.ndarray, np.ndarray]:
    dv, du = np.diff(s.u), np.diff(s.y)
    ok = np.abs(dv) > 1e-9 * (np.ptp(s.u) or 1.0)
    slope = du[ok] / dv[ok]
    return slope[dv[ok] > 0], slope[dv[ok] < 0]


def _ext_initial(s: Series, st: dict[str, object]) -> dict[str, float]:
    """Slopes from quantiles of the local slopes (rising: m_b inside, m_r on the right line;
    falling: m_t, m_l); intercepts from the extreme samples those lines bound."""
    rise, fall = _slopes(s)
    q = lambda a, p, d: float(np.quantile(a, p)) if a.size else d  # noqa: E731
    m_b, m_t = max(q(rise, 0.2, _EXT_DEFAULT.m_b), 0.0), max(q(fall, 0.2, _EXT_DEFAULT.m_t), 0.0)
    m_r = max(q(rise, 0.9, _EXT_DEFAULT.m_r), 2.0 * max(m_b, m_t) + 1e-3)
    m_l = max(q(fall, 0.9, _EXT_DEFAULT.m_l), 2.0 * max(m_b, m_t) + 1e-3)
    v, u = s.u, s.y
    return {
        "m_r": m_r, "m_l": m_l, "m_t": m_t, "m_b": m_b,
        "c_t": float(np.max(u - m_t * v)), "c_b": float(np.min(u - m_b * v)),
        "c_r": float(np.max(v - u / m_r)), "c_l": float(np.min(v - u / m_l)),
    }  # fmt: skip


def _smc_overrides(family: str, mapping: dict[str, str]) -> Callable[[dict], dict[str, str]]:
    def overrides(v: dict[str, float]) -> dict[str, str]:
        return {"hysteresis": family, **{mapping.get(k, k): _fmt(x) for k, x in v.items()}}

    return overrides


EXTENDED = Law(
    "extended", "SMC paper's extended piecewise-linear hysteresis (outer slopes tied: "
    "m_s = m_r, m_i = m_l)", "nonlinear",
    lambda st: _EXT_PARAMS,
    lambda v, s, st: ExtendedHysteresis(**v).simulate(s.u),
    _ext_initial,
    _SMC_UNITS, scenario=_smc_overrides("extended", {}), scenario_kind=_SMC,
    reference={p.name: float(getattr(_EXT_DEFAULT, p.name)) for p in _EXT_PARAMS},
)  # fmt: skip


def _backlash_initial(s: Series, st: dict[str, object]) -> dict[str, float]:
    """Slope: the steep local slopes (engaged); gap edges: the extreme ``v − u/slope``."""
    rise, fall = _slopes(s)
    both = np.abs(np.concatenate([rise, fall]))
    slope = float(np.quantile(both, 0.9)) if both.size else _io_slope(s)
    slope = max(slope, 1e-6)
    gap = s.u - s.y / slope
    return {"slope": slope, "c_r": float(np.max(gap)), "c_l": float(np.min(gap))}


_BACKLASH_U_MAX = inspect.signature(ExtendedHysteresis.backlash).parameters["u_max"].default
BACKLASH = Law(
    "backlash", "backlash special case: u⁺ = max(slope (v − c_r), min(slope (v − c_l), u⁻))",
    "nonlinear",
    lambda st: (
        Param("slope", 0.0, INF, "out/in", "slope m_r = m_l", "input travel beyond the gap"),
        Param("c_r", -INF, INF, "in", "right edge of the gap", "rising input engaging"),
        Param("c_l", -INF, INF, "in", "left edge of the gap", "falling input engaging"),
    ),
    lambda v, s, st: ExtendedHysteresis.backlash(
        v["slope"], v["c_r"], v["c_l"], v["u_max"]
    ).simulate(s.u),
    _backlash_initial,
    units=_SMC_UNITS,
    held={"u_max": (_BACKLASH_U_MAX, "the top/bottom lines ±u_max lie outside the data")},
    scenario=_smc_overrides("backlash", {"slope": "m_r", "u_max": "backlash_u_max"}),
    scenario_kind=_SMC,
)  # fmt: skip


def _zone_edge(s: Series, pick: Callable, default: float) -> float:
    """Extreme input at which the output is still (nearly) zero."""
    inside = np.abs(s.y) <= 1e-3 * (np.ptp(s.y) or 1.0)
    return float(pick(s.u[inside])) if inside.any() else default


DEAD_ZONE = Law(
    "dead_zone",
    "dead-zone special case: u = m_s (v − c_r) above c_r, 0 inside, m_i (v − c_l) below c_l",
    "nonlinear",
    lambda st: (
        Param("m_s", 0.0, INF, "out/in", "slope above the zone", "input above c_r"),
        Param("m_i", 0.0, INF, "out/in", "slope below the zone", "input below c_l"),
        Param("c_r", -INF, INF, "in", "upper edge of the zone", "input crossing c_r"),
        Param("c_l", -INF, INF, "in", "lower edge of the zone", "input crossing c_l"),
    ),
    lambda v, s, st: ExtendedHysteresis.dead_zone(v["m_s"], v["m_i"], v["c_r"], v["c_l"]).simulate(
        s.u
    ),
    lambda s, st: {
        "m_s": max(_io_slope(s), 1e-6),
        "m_i": max(_io_slope(s), 1e-6),
        "c_r": _zone_edge(s, np.max, 0.25 * float(np.max(s.u))),
        "c_l": _zone_edge(s, np.min, 0.25 * float(np.min(s.u))),
    },
    units=_SMC_UNITS,
    scenario=_smc_overrides("deadzone", {"m_s": "m_r", "m_i": "m_l"}),
    scenario_kind=_SMC,
)

LAWS: dict[str, Law] = {
    law.name: law
    for law in (
        LINEAR, CUBIC, HYSTERETIC, BOUC_WEN, DAHL, PRANDTL_ISHLINSKII, MAXWELL_SLIP,
        EXTENDED, BACKLASH, DEAD_ZONE,
    )
}  # fmt: skip


def get_law(name: str) -> Law:
    try:
        return LAWS[name]
    except KeyError:
        raise IdentifyInputError(f"unknown law '{name}'; choose one of {', '.join(LAWS)}") from None

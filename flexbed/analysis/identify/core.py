"""``identify``: data → aligned series → law problem → fit → residuals on fit and validation.

The validation part is the last ``validate`` fraction of the samples; the fitted model is
simulated over the whole record (its memory runs through the fitting part into the validation
part, as it would on the real joint) and the residuals are reported on each part separately:
RMS ``√mean(r²)`` and normalised ``RMS / std(y)`` of that part.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from flexbed.analysis.identify.data import (
    IdentifyInputError,
    Series,
    align,
    default_delay,
    load_table,
    pick,
)
from flexbed.analysis.identify.eiv import InputError, detect_input_error, latent_input
from flexbed.analysis.identify.fit import Fit, Problem, fit
from flexbed.analysis.identify.laws import Law, get_law

__all__ = ["MIN_SAMPLES", "TIME_LIMIT", "Request", "Result", "identify", "residual_stats"]

#: Default time limit of a fit [s] (``--time-limit``): the nonlinear multi-start search stops
#: there and keeps the best completed start (see :mod:`.fit`).
TIME_LIMIT = 600.0

#: Fewest fitting samples per free parameter (and at least ``MIN_SAMPLES`` in all).
SAMPLES_PER_PARAM = 5
MIN_SAMPLES = 20


@dataclass(frozen=True)
class Request:
    """What to identify: see ``flexbed identify --help``."""

    data: Path
    law: str
    input: str
    output: str
    velocity: str | None = None
    fix: dict[str, str] = field(default_factory=dict)
    init: dict[str, str] = field(default_factory=dict)
    validate: float = 0.25
    delay: int | None = None
    initial_input: float = 0.0
    starts: int | None = None
    #: Time limit of the fit [s] (None: none).
    time_limit: float | None = TIME_LIMIT
    #: ``auto``: detect a quantised or noisy input and fit on its latent estimate
    #: (:mod:`.eiv`); ``ignore``: take the input as exact.
    input_errors: str = "auto"


@dataclass(frozen=True)
class Result:
    request: Request
    law: Law
    problem: Problem
    fit: Fit
    series: Series
    n_fit: int
    prediction: np.ndarray
    notes: tuple[str, ...]
    input_error: InputError | None = None

    @property
    def values(self) -> dict[str, float]:
        return self.problem.values(self.fit.theta)

    def part_stats(self, part: str) -> dict[str, float | int | None] | None:
        sl = slice(0, self.n_fit) if part == "fit" else slice(self.n_fit, None)
        y = self.series.y[sl]
        if len(y) == 0:
            return None
        return residual_stats(y, self.prediction[sl])


def residual_stats(y: np.ndarray, yhat: np.ndarray) -> dict[str, float | int | None]:
    r = y - yhat
    rms = float(np.sqrt(np.mean(r**2)))
    sd = float(np.std(y))
    return {
        "samples": len(y),
        "rms": rms,
        "normalised": rms / sd if sd > 0 else None,
        "max_abs": float(np.max(np.abs(r))),
    }


def _floats(kind: str, items: dict[str, str], allowed: set[str]) -> dict[str, float]:
    out = {}
    for key, text in items.items():
        if key not in allowed:
            raise IdentifyInputError(
                f"unknown parameter '{key}' in --{kind}; valid: {', '.join(sorted(allowed))}"
            )
        try:
            value = float(text)
        except ValueError:
            value = math.nan
        if not math.isfinite(value):
            raise IdentifyInputError(f"bad value --{kind} {key}={text!r}; expected a finite number")
        out[key] = value
    return out


STRUCTURE_KEYS = {
    "prandtl_ishlinskii": {"plays", "r_max", "radii"},
    "maxwell_slip": {"elements"},
}


def build_problem(law: Law, s: Series, fix: dict[str, str], init: dict[str, str]) -> Problem:
    skeys = STRUCTURE_KEYS.get(law.name, set())
    structure = law.structure(s, {k: v for k, v in fix.items() if k in skeys})
    params = law.params(structure)
    names = {p.name for p in params} | set(law.held)
    fixed = {k: v for k, (v, _) in law.held.items()}
    fixed.update(_floats("fix", {k: v for k, v in fix.items() if k not in skeys}, names | skeys))
    free = tuple(p for p in params if p.name not in fixed)
    held_init = sorted(set(init) & set(fixed))
    if held_init:
        why = "; ".join(f"{k}: {law.held[k][1]}" for k in held_init if k in law.held)
        raise IdentifyInputError(
            f"--init {', '.join(held_init)}: held fixed"
            + (f" ({why})" if why else "")
            + "; use --fix to choose its value"
        )
    start = law.initial(s, structure)
    start.update(_floats("init", init, {p.name for p in free}))
    for p in free:
        if not (p.lower <= start[p.name] <= p.upper):
            start[p.name] = min(max(start[p.name], p.lower), p.upper)
    return Problem(law, structure, fixed, free, {p.name: float(start[p.name]) for p in free})


def identify(req: Request) -> Result:
    """Load, align, fit and evaluate (see the module doc); input errors raise
    :class:`~flexbed.analysis.identify.data.IdentifyInputError`."""
    law = get_law(req.law)
    if not (0.0 <= req.validate < 1.0):
        raise IdentifyInputError(f"need 0 <= --validate < 1, got {req.validate}")
    t_or_none, table = load_table(req.data)
    u, y = pick(table, "input", req.input), pick(table, "output", req.output)
    t = np.arange(len(u), dtype=float) if t_or_none is None else t_or_none
    notes: list[str] = []
    velocity = req.velocity
    udot = None
    if law.needs_rate:
        if velocity is None and f"{req.input}_velocity" in table:
            velocity = f"{req.input}_velocity"
        if velocity is not None:
            udot = pick(table, "velocity", velocity)
        else:
            if t_or_none is None or len(t) < 3 or not np.all(np.diff(t) > 0):
                raise IdentifyInputError(
                    f"law {law.name} needs the input rate (damping D): give --velocity CHANNEL "
                    "or a strictly increasing time column t"
                )
            udot = np.gradient(u, t)
            notes.append("input rate: numerical derivative of the input (np.gradient along t)")
    if req.input_errors not in ("auto", "ignore"):
        raise IdentifyInputError(f"unknown input_errors {req.input_errors!r}; use auto or ignore")
    if req.time_limit is not None and not (req.time_limit > 0):
        raise IdentifyInputError(f"need --time-limit > 0 seconds, got {req.time_limit}")
    err, window, rate_latent = None, 0, False
    if req.input_errors == "auto":
        err = detect_input_error(u)
        if err.present:
            u, udot, window, rate_latent = _latent(
                law, t, t_or_none, u, udot, err, req, velocity, notes
            )
        else:
            err = None
    delay = default_delay(req.input, req.output) if req.delay is None else req.delay
    s = align(t, u, y, udot, (req.input, req.output, velocity), delay, req.initial_input)
    if delay:
        notes.append(
            f"output row k paired with input row k-{delay}; inputs before the record: "
            f"{req.initial_input:g}"
        )
    n_fit = len(s) - round(req.validate * len(s))
    pb = build_problem(law, s.part(slice(0, n_fit)), req.fix, req.init)
    pb = dataclasses.replace(pb, input_error=err, window=window, rate_latent=rate_latent)
    need = max(MIN_SAMPLES, SAMPLES_PER_PARAM * len(pb.free))
    if n_fit < need:
        raise IdentifyInputError(
            f"too few samples: {n_fit} to fit {len(pb.free)} parameters of law {law.name} "
            f"(need at least {need}); record longer or lower --validate"
        )
    if np.ptp(s.u[:n_fit]) == 0:
        raise IdentifyInputError(f"the input '{req.input}' is constant: nothing to identify")
    kwargs = {} if req.starts is None else {"starts": req.starts}
    deadline = None if req.time_limit is None else time.monotonic() + req.time_limit
    result = fit(pb, s.part(slice(0, n_fit)), deadline=deadline, **kwargs)
    if result.time_limited:
        notes.append(
            f"TIME-LIMITED: the fit stopped at the time limit of {req.time_limit:g} s; the best "
            "completed start is reported (raise --time-limit for the full search)"
        )
    prediction = pb.predict(result.theta, s)
    return Result(req, law, pb, result, s, n_fit, prediction, tuple(notes), err)


def _latent(
    law: Law,
    t: np.ndarray,
    t_or_none: np.ndarray | None,
    u: np.ndarray,
    udot: np.ndarray | None,
    err: InputError,
    req: Request,
    velocity: str | None,
    notes: list[str],
) -> tuple[np.ndarray, np.ndarray | None, int, bool]:
    """The latent input (and rate) replacing a quantised or noisy measured input (:mod:`.eiv`),
    the window, and whether the rate is the latent input's derivative."""
    xs, rate, window = latent_input(t, u, err)
    removed = float(np.sqrt(np.mean((u - xs) ** 2)))
    notes.append(
        f"errors in the input: '{req.input}' is {err.describe(law.units[0])}; fitted on its "
        f"latent estimate (Savitzky–Golay, quadratic, {window} samples, removing "
        f"{removed:.3g} RMS), standard errors with the input error propagated"
    )
    if law.needs_rate:
        if velocity is None or udot is None or detect_input_error(udot).present:
            notes[:] = [n for n in notes if not n.startswith("input rate:")]
            if t_or_none is None:  # a rate per sample would be wrong: smooth the channel
                notes.append("input rate: the velocity channel, smoothed (no time column)")
                return xs, latent_input(t, udot, detect_input_error(udot))[0], window, False
            notes.append("input rate: the derivative of the latent input")
            return xs, rate, max(window, 1), True
    return xs, udot, max(window, 1), False

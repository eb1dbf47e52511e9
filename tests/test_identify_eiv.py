"""Identification with a quantised or noisy input (errors in variables, docs/identification.md):
detection, the one-line diagnosis naming the input's resolution, the latent-input fit against a
Monte-Carlo spread, and the time limit of the multi-start fits."""

from __future__ import annotations

import math

import numpy as np
import pytest
from identify_cases import CASES

from flexbed.analysis.identify import NotIdentifiableError, Request, identify
from flexbed.analysis.identify.eiv import detect_input_error
from flexbed.analysis.identify.fit import TimeLimitError


def test_detects_a_quantum_a_noise_level_and_an_exact_input() -> None:
    t = np.linspace(0.0, 2.0, 4000)
    x = 0.1 * np.sin(2 * np.pi * 3 * t) * np.exp(-t)
    theta = 300.0 + 0.7 * t  # a large motor angle, as in a joint whose torsion is θ_m − q_m
    q = 2 * np.pi / 2**14
    enc = q * np.round((theta + x) / q) - q * np.round(theta / q)
    err = detect_input_error(enc)
    assert err.quantum == pytest.approx(q, rel=1e-9)
    assert err.noise == pytest.approx(np.std(enc - x), rel=0.1)  # two roundings: ≈ Δ/√6
    noisy = x + 1e-4 * np.random.default_rng(0).standard_normal(len(x))
    e2 = detect_input_error(noisy)
    assert e2.quantum is None and e2.noise == pytest.approx(1e-4, rel=0.05)
    assert not detect_input_error(x).present  # a smooth signal is not noise


def _noisy_case(law: str, sx: float, seed: int, path, n: int = 2000):
    case = CASES[law]
    d = case.data(n)
    rng = np.random.default_rng(100 + seed)
    d["y"] = d["y"] + 0.02 * float(np.std(d["y"])) * rng.standard_normal(n)
    d["x"] = d["x"] + sx * rng.standard_normal(n)
    np.savez(path, **d)
    return case


@pytest.mark.parametrize("law", ["linear", "cubic"])
def test_latent_input_removes_the_bias_and_sigma_matches_the_monte_carlo_spread(
    law, tmp_path
) -> None:
    """Input noise 3 % of the torsion amplitude (2000 samples, 2 % output noise), 6 seeded
    replicates: least squares on the raw input is biased by > 2σ on average (measured 2.6σ in k
    for linear, 2.9σ in p for cubic); on the latent input the mean error is < 1σ and the
    replicates' spread is within a factor 2 of the reported σ (measured 1.3–1.4 over 20)."""
    raw, eiv = [], []
    for seed in range(6):
        case = _noisy_case(law, 3e-3, seed, tmp_path / f"{seed}.npz")
        for mode, out in (("ignore", raw), ("auto", eiv)):
            r = identify(Request(tmp_path / f"{seed}.npz", law, "x", "y", input_errors=mode))
            names = [p.name for p in r.problem.free]
            out.append((np.array([r.fit.theta[i] - case.true[k] for i, k in enumerate(names)]),
                        r.fit.stderr.copy()))  # fmt: skip
        assert any("errors in the input" in note for note in r.notes)
    E_raw = np.array([e / s for e, s in raw])
    assert np.max(np.abs(E_raw.mean(axis=0))) > 2.0  # the naive fit is biased
    E = np.array([e for e, _ in eiv])
    S = np.array([s for _, s in eiv])
    assert np.all(np.abs((E / S).mean(axis=0)) < 1.0)
    ratio = E.std(axis=0, ddof=1) / S.mean(axis=0)
    assert np.all((ratio > 0.5) & (ratio < 2.0)), ratio


def test_quantised_torsion_names_the_stop_band_not_the_excitation(tmp_path) -> None:
    """A torsion quantum Δ with k_stick·Δ ≥ 2c (here 2e5 × 2e-3 = 400 ≥ 200 N m): one quantum
    spans the pre-sliding band, so k_stick is not identifiable whatever the excitation."""
    case = CASES["hysteretic"]
    d = case.data(2000)
    step = 2e-3
    d["x"] = step * np.round(d["x"] / step)
    np.savez(tmp_path / "q.npz", **d)
    with pytest.raises(NotIdentifiableError) as exc:
        identify(Request(tmp_path / "q.npz", "hysteretic", "x", "y", time_limit=120))
    text = str(exc.value)
    assert "\n" not in text and "k_stick·Δ" in text and "excite more" not in text
    assert "pre-sliding band" in text and "quantised to Δ = 0.002" in text


def test_time_limit_fails_in_one_line_with_the_best_point(tmp_path) -> None:
    case = CASES["hysteretic"]
    path = case.write(tmp_path / "d.npz", 0.02, 1)
    with pytest.raises(TimeLimitError) as exc:
        identify(Request(path, "hysteretic", "x", "y", time_limit=1e-6))
    text = str(exc.value)
    assert "\n" not in text and "--init k=" in text and "--time-limit" in text
    with pytest.raises(Exception, match="time-limit > 0"):
        identify(Request(path, "hysteretic", "x", "y", time_limit=math.nan))


def test_time_limit_keeps_the_best_completed_start(tmp_path, monkeypatch) -> None:
    """A clock that reaches the limit during the second start: the first start's optimum is
    reported, marked TIME-LIMITED in the method and the notes."""
    import time as time_module

    from flexbed.analysis.identify import fit as fit_module

    case = CASES["hysteretic"]
    path = case.write(tmp_path / "d.npz", 0.02, 1)
    calls = {"n": 0, "limit": math.inf}
    real = fit_module.least_squares if hasattr(fit_module, "least_squares") else None
    assert real is None  # least_squares is imported inside the fit

    import scipy.optimize

    original = scipy.optimize.least_squares

    def counted(*args, **kwargs):
        calls["n"] += 1
        if calls["n"] == 2:  # the second start begins: the clock jumps past the limit
            calls["limit"] = 0.0
        return original(*args, **kwargs)

    clock = time_module.monotonic
    monkeypatch.setattr(scipy.optimize, "least_squares", counted)
    monkeypatch.setattr(
        time_module, "monotonic", lambda: clock() + (1e9 if calls["limit"] == 0.0 else 0.0)
    )
    res = identify(Request(path, "hysteretic", "x", "y", time_limit=1000.0, starts=3))
    assert res.fit.time_limited and "TIME-LIMITED" in res.fit.method
    assert any("TIME-LIMITED" in n for n in res.notes)
    assert res.fit.starts == 1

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
    # two roundings (≈ Δ/√6); the difference estimate reads a slowly moving staircase low
    assert err.noise == pytest.approx(np.std(enc - x), rel=0.25)
    noisy = x + 1e-4 * np.random.default_rng(0).standard_normal(len(x))
    e2 = detect_input_error(noisy)
    assert e2.quantum is None and e2.noise == pytest.approx(1e-4, rel=0.05)
    assert not detect_input_error(x).present  # a smooth signal is not noise
    # nor are the jumps of a switching command or a staircase of a few levels
    assert not detect_input_error(np.sign(np.sin(2 * np.pi * t))).present
    assert not detect_input_error(0.1 * np.round(10 * np.sin(2 * np.pi * t))).present


REPLICATES = 10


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
    """White input noise σ = 5e-3 rad on a torsion of ±0.14 rad (1000 samples, 2 % output
    noise), 10 seeded replicates: least squares on the raw input is biased by > 2σ on average
    (measured over 20 replicates, tools/identify_recovery.py --eiv: −3.1σ in k for linear,
    −3.2σ in p for cubic); on the latent input the mean error is < 1σ and the mean (error/σ)²
    near 1 (measured over 20: 1.15 linear, 0.82 cubic)."""
    raw, eiv = [], []
    for seed in range(REPLICATES):
        case = _noisy_case(law, 5e-3, seed, tmp_path / f"{seed}.npz", n=1000)
        for mode, out in (("ignore", raw), ("auto", eiv)):
            r = identify(Request(tmp_path / f"{seed}.npz", law, "x", "y", input_errors=mode))
            names = [p.name for p in r.problem.free]
            out.append((np.array([r.fit.theta[i] - case.true[k] for i, k in enumerate(names)]),
                        r.fit.stderr.copy()))  # fmt: skip
        assert any("errors in the input" in note for note in r.notes)
    E_raw = np.array([e / s for e, s in raw])
    assert np.max(np.abs(E_raw.mean(axis=0))) > 2.0  # the naive fit is biased
    Z = np.array([e / s for e, s in eiv])
    assert np.all(np.abs(Z.mean(axis=0)) < 1.0), Z.mean(axis=0)
    assert 0.4 < float(np.mean(Z**2)) < 2.0, Z  # (error/σ)² averages 1 if σ is the spread


def test_quantised_torsion_names_the_stop_band_not_the_excitation(tmp_path) -> None:
    """A torsion quantum Δ with k_stick·Δ ≥ 2c (here 2e5 × 1.5e-3 = 300 ≥ 200 N m; 115 levels
    over the record): one quantum spans the pre-sliding band, so k_stick is not identifiable
    whatever the excitation."""
    case = CASES["hysteretic"]
    d = case.data(800)
    step = 1.5e-3
    d["x"] = step * np.round(d["x"] / step)
    np.savez(tmp_path / "q.npz", **d)
    with pytest.raises(NotIdentifiableError) as exc:
        identify(Request(tmp_path / "q.npz", "hysteretic", "x", "y", time_limit=120))
    text = str(exc.value)
    assert "\n" not in text and "k_stick·Δ" in text and "excite more" not in text
    assert "pre-sliding band" in text and "quantised to Δ = 0.0015" in text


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
    """The clock passes the limit as the second start begins: the first start's optimum is
    reported, marked TIME-LIMITED in the method and the notes."""
    import time
    import types

    import scipy.optimize

    from flexbed.analysis.identify import fit as fit_module

    path = CASES["hysteretic"].write(tmp_path / "d.npz", 0.02, 1)
    starts = {"n": 0}
    original = scipy.optimize.least_squares

    def counted(*args, **kwargs):
        starts["n"] += 1
        return original(*args, **kwargs)

    def clock() -> float:  # jumps past any limit once the second start is under way
        return time.monotonic() + (1e9 if starts["n"] >= 2 else 0.0)

    monkeypatch.setattr(scipy.optimize, "least_squares", counted)
    monkeypatch.setattr(fit_module, "time", types.SimpleNamespace(monotonic=clock))
    res = identify(Request(path, "hysteretic", "x", "y", time_limit=1000.0, starts=3))
    assert res.fit.time_limited and "TIME-LIMITED" in res.fit.method
    assert any("TIME-LIMITED" in n for n in res.notes)
    assert res.fit.starts == 1 and starts["n"] == 2
    monkeypatch.undo()
    full = identify(Request(path, "hysteretic", "x", "y", starts=3))
    assert not full.fit.time_limited and full.fit.starts >= 2


@pytest.mark.slow
def test_hysteretic_latent_input_sigma_against_monte_carlo(tmp_path) -> None:
    """The VTS hysteretic law with white torsion noise 3e-4 rad (k_stick·σ = 60 N m against
    2c = 200 N m; 2 % output noise), 5 seeded replicates of 2000 samples: on the latent input
    every parameter's mean error is within 1.5σ and the mean (error/σ)² is near 1 (measured
    0.89; least squares on the raw input: k_stick −56σ on average, mean (error/σ)² 625)."""
    E, S = [], []
    for seed in range(5):
        case = _noisy_case("hysteretic", 3e-4, seed, tmp_path / f"{seed}.npz")
        r = identify(Request(tmp_path / f"{seed}.npz", "hysteretic", "x", "y"))
        names = [p.name for p in r.problem.free]
        E.append([r.fit.theta[i] - case.true[k] for i, k in enumerate(names)])
        S.append(r.fit.stderr)
    Z = np.array(E) / np.array(S)
    assert np.all(np.abs(Z.mean(axis=0)) < 1.5), Z.mean(axis=0)
    assert 0.4 < float(np.mean(Z**2)) < 2.0

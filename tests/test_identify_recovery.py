"""Parameter recovery from simulated data with known parameters, for every law.

Exact data → recovered to ≤ 1e-6 relative. Output noise (seeded, 2 % of the output's standard
deviation, white) → every true value inside ±3 standard errors on several seeds: the standard
errors come from the Jacobian at the optimum and the residual variance, so this checks the
reported uncertainty as well as the estimate.
"""

from __future__ import annotations

import numpy as np
import pytest
from identify_cases import CASES

from flexbed.analysis.identify import LAWS, Request, identify

EXACT_RTOL = 1e-6
NOISE = 0.02
SEEDS = (1, 2, 3)


def test_every_law_has_a_case() -> None:
    assert set(CASES) == set(LAWS)


def _identify(case, path, **kw):
    return identify(Request(path, case.law, "x", "y", fix=dict(case.fix), **kw))


@pytest.mark.parametrize("law", sorted(CASES))
def test_exact_data_recovers_the_parameters(law, tmp_path) -> None:
    case = CASES[law]
    res = _identify(case, case.write(tmp_path / "d.npz"))
    values = res.values
    for name, true in case.true.items():
        assert values[name] == pytest.approx(true, rel=EXACT_RTOL, abs=EXACT_RTOL * 1e-3), name
    assert res.part_stats("validation")["normalised"] < 1e-6


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("law", sorted(CASES))
def test_noisy_data_true_value_within_three_sigma(law, seed, tmp_path) -> None:
    case = CASES[law]
    res = _identify(case, case.write(tmp_path / "d.npz", NOISE, seed))
    names = [p.name for p in res.problem.free]
    for i, name in enumerate(names):
        err, se = res.fit.theta[i] - case.true[name], res.fit.stderr[i]
        assert se > 0, name
        what = f"{name}: {res.fit.theta[i]:.6g} vs {case.true[name]} ± {se:.3g}"
        assert abs(err) <= 3.0 * se, what
    # the residual is the noise: its RMS matches the added standard deviation
    sd = NOISE * float(np.std(case.data()["y"]))
    assert res.part_stats("fit")["rms"] == pytest.approx(sd, rel=0.2)


@pytest.mark.parametrize("law", sorted(CASES))
def test_quantised_noisy_output_true_value_within_three_sigma(law, tmp_path) -> None:
    """Output quantised to a step of 3 % of its standard deviation after 1 % noise (a sensor
    with a coarse ADC): the quantisation acts as extra, dithered noise."""
    case = CASES[law]
    d = case.data()
    sd = float(np.std(d["y"]))
    rng = np.random.default_rng(11)
    step = 0.03 * sd
    d["y"] = step * np.round((d["y"] + 0.01 * sd * rng.standard_normal(len(d["y"]))) / step)
    np.savez(tmp_path / "q.npz", **d)
    res = _identify(case, tmp_path / "q.npz")
    for i, p in enumerate(res.problem.free):
        err, se = res.fit.theta[i] - case.true[p.name], res.fit.stderr[i]
        assert abs(err) <= 3.0 * se, (
            f"{p.name}: {res.fit.theta[i]:.6g} vs {case.true[p.name]} ± {se:.3g}"
        )


@pytest.mark.parametrize("law", ["hysteretic", "maxwell_slip"])
def test_long_records_fitted_on_reversals_then_polished(law, tmp_path, monkeypatch) -> None:
    """Above ``MAX_FIT_SAMPLES`` the starts run on a subsequence that keeps every reversal
    (exact for these operators) and the optimum is polished on every sample, so the estimate
    is the one its standard errors describe."""
    from flexbed.analysis.identify import fit as fit_module

    monkeypatch.setattr(fit_module, "MAX_FIT_SAMPLES", 120)
    case = CASES[law]
    short = fit_module.reduced(
        identify(Request(case.write(tmp_path / "e.npz"), law, "x", "y")).series
    )
    assert len(short) < 400
    res = _identify(case, case.write(tmp_path / "d.npz", NOISE, 5))
    assert "polished on all 300" in res.fit.method
    for i, p in enumerate(res.problem.free):
        assert abs(res.fit.theta[i] - case.true[p.name]) <= 3.0 * res.fit.stderr[i], p.name


@pytest.mark.slow
def test_bouc_wen_with_free_exponent(tmp_path) -> None:
    """n ≠ 1 takes the library's RK4 path; the exponent is recovered with the rest."""
    from identify_cases import Case

    from hysteresis import BoucWen

    true = {"k": 2.0, "ratio": 0.2, "beta": 3.0, "gamma": 1.0, "n": 2.0}
    case = Case("bouc_wen", true, lambda v: BoucWen(A=1.0, **v))
    res = identify(Request(case.write(tmp_path / "d.npz", n=300), "bouc_wen", "x", "y"))
    for name, value in true.items():
        assert res.values[name] == pytest.approx(value, rel=EXACT_RTOL), name

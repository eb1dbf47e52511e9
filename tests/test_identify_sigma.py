"""The identification's standard errors are the spread of the estimates over repeated noisy
experiments (Monte Carlo), not merely an upper bound.

The cubic joint law (three free parameters) on few samples, so that the residual variance's
degrees of freedom matter: with ``n − p`` the mean of σ̂² over the draws equals the variance
of the estimates; with ``n`` it falls short by ``(n − p)/n`` (here 25 %).
"""

from __future__ import annotations

import numpy as np

from flexbed.analysis.identify.core import build_problem
from flexbed.analysis.identify.data import Series
from flexbed.analysis.identify.fit import fit
from flexbed.analysis.identify.laws import CUBIC

N_SAMPLES, DRAWS, SIGMA = 12, 1500, 2.0
TRUE = {"k": 1e4, "p": 1e7, "D": 50.0}


def test_standard_errors_match_the_monte_carlo_spread():
    t = np.linspace(0.0, 1.0, N_SAMPLES)
    x = 0.02 * np.sin(2 * np.pi * 1.3 * t) + 0.01 * np.cos(2 * np.pi * 0.4 * t)
    xd = np.gradient(x, t)
    clean = Series(t, x, np.zeros_like(x), xd, "x", "tau", "xdot", 0)
    pb0 = build_problem(CUBIC, clean, {}, {})
    names = [p.name for p in pb0.free]
    y_true = pb0.predict(np.array([TRUE[n] for n in names]), clean)
    rng = np.random.default_rng(20231)
    thetas, variances = [], []
    for _ in range(DRAWS):
        y = y_true + SIGMA * rng.standard_normal(N_SAMPLES)
        s = Series(t, x, y, xd, "x", "tau", "xdot", 0)
        f = fit(build_problem(CUBIC, s, {}, {}), s)
        thetas.append(f.theta)
        variances.append(f.stderr**2)
    thetas, variances = np.array(thetas), np.array(variances)
    assert np.all(np.min(thetas, axis=0) > 0)  # the bounds (>= 0) never acted: a linear fit
    spread = np.var(thetas, axis=0, ddof=1)
    reported = np.mean(variances, axis=0)
    # 1500 draws: the variance estimate's relative std is sqrt(2/1499) ≈ 3.7 %, the mean of
    # σ̂² (9 dof) ≈ 1.2 %: 12 % is > 3σ of their ratio, half the 25 % a wrong dof gives
    np.testing.assert_allclose(reported / spread, 1.0, atol=0.12, err_msg=str(names))
    bias = np.mean(thetas, axis=0) - np.array([TRUE[n] for n in names])
    assert np.all(np.abs(bias) < 4 * np.sqrt(spread / DRAWS))  # unbiased (linear model)

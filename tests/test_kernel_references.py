"""Independent references for kernel branches no other test pinned down (each was found by a
seeded edit of tests/mutants.py that survived the mutation check)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from controllers.smc import BacklashSMC, HysteresisBounds, OneLinkModel, Theorem31SMC
from hysteresis import BoucWen, ExtendedHysteresis, Segment


def _bouc_wen_z(op: BoucWen, u0: float, u1: float, z0: float) -> float:
    """The textbook Bouc–Wen ODE ``ż = A u̇ − β |u̇| |z|^{n−1} z − γ u̇ |z|^n`` along a monotone
    move ``u0 → u1``, integrated in ``u`` by scipy."""
    sg = np.sign(u1 - u0)

    def rhs(_, z):
        return [op.A - op.beta * sg * abs(z[0]) ** (op.n - 1) * z[0] - op.gamma * abs(z[0]) ** op.n]

    sol = solve_ivp(rhs, (u0, u1), [z0], rtol=1e-12, atol=1e-14)
    return float(sol.y[0, -1])


@pytest.mark.parametrize("n", [2.0, 1.5])
def test_bouc_wen_rk4_path_follows_the_ode_through_reversals(n):
    """``n ≠ 1`` takes the RK4 path; after each reversal ``z`` and ``u̇`` have opposite signs,
    where ``β`` and ``γ`` enter as ``γ − β`` (they would not be told apart on virgin loading)."""
    op = BoucWen(2.0, 0.2, 3.0, 0.6, 0.4, n=n, max_substep=0.002)
    knots = [0.0, 3.0, -1.0, 2.0, 1.2]
    s = op.initial_state(knots[0])
    z_ref = float(s[1])
    for u0, u1 in itertools.pairwise(knots):
        z_ref = _bouc_wen_z(op, u0, u1, z_ref)
        for u in np.linspace(u0, u1, 9)[1:]:  # the operator in steps along the same move
            s = op.advance(float(u), s)
        assert s[1] == pytest.approx(z_ref, abs=1e-8)
        assert op.output(u1, s) == pytest.approx(0.2 * 2.0 * u1 + 0.8 * 2.0 * z_ref, abs=1e-8)


def test_backlash_law_uses_each_side_s_own_intercept_bound():
    """An asymmetric backlash (``c_r ≠ −c_l``) has different intercept bounds ``ρ_c`` on its right
    and left lines; the special-case law equals Theorem 3.1 on both sides."""
    h = ExtendedHysteresis.backlash(slope=5.0, c_r=1.5, c_l=-0.5, u_max=1e3)
    b = HysteresisBounds(h, 0.15, 0.35, structure="backlash")
    r, l_ = b.line(Segment.RIGHT), b.line(Segment.LEFT)
    assert r.rho_c != pytest.approx(l_.rho_c)  # otherwise this test could not tell them apart
    model = OneLinkModel()
    general = Theorem31SMC(model, lam=5.0, bounds=b)
    special = BacklashSMC(
        model, lam=5.0, slope=5.0, c_r=1.5, c_l=-0.5, rho_m=r.rho_m, rho_cr=r.rho_c,
        rho_cl=l_.rho_c,
    )  # fmt: skip
    states = np.random.default_rng(3).uniform([-2.5, -6.0], [2.5, 6.0], size=(60, 2))
    for x1, x2 in states:
        _, w, rr, rho = general.surface(x1, x2)
        for side in ("rise", "fall"):
            a, c = getattr(general, side)(w, rr, rho), getattr(special, side)(w, rr, rho)
            assert c[0] == pytest.approx(a[0], rel=1e-12, abs=1e-12), (side, x1, x2)

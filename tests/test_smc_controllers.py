"""SMC controllers (no MuJoCo): worst-case margins, segment domains, special-case reductions."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from controllers.smc import (
    BacklashSMC,
    DeadZoneSMC,
    HysteresisBounds,
    Lemma31SMC,
    LineBound,
    OneLinkModel,
    Theorem31SMC,
)
from hysteresis import ExtendedHysteresis, InvalidParameterError, Segment

RNG_SEED = 1234
STATES = np.random.default_rng(RNG_SEED).uniform([-2.5, -6.0], [2.5, 6.0], size=(150, 2))


def _random_members(bounds: HysteresisBounds, n: int, seed: int) -> list[ExtendedHysteresis]:
    """Random parameter sets inside the box plus a few of its vertices."""
    rng = np.random.default_rng(seed)
    names = bounds.perturbed_names
    out = [
        bounds.perturb({k: 1 + bounds.delta(k) * rng.uniform(-1, 1) for k in names})
        for _ in range(n)
    ]
    vertices = list(bounds.vertices())
    out += [vertices[i] for i in rng.choice(len(vertices), size=8, replace=False)]
    return out


def _lower(h: ExtendedHysteresis, v: float) -> float:
    """Lowest u any admissible state can deliver at v: the rising boundary."""
    return h.output(v, h.initial_state(-1e3))


def _upper(h: ExtendedHysteresis, v: float) -> float:
    """Highest u at v: the falling boundary."""
    return h.output(v, h.initial_state(1e3))


def _sliding_margin(ctl, members, use_choice=lambda c: c[0]) -> float:
    """min over states and parameter sets of (r u + w − ρ̄) for s<0 and (−ρ̄ − r u − w) for s>0,
    with u the worst delivered input for the controller's one-sided commands."""
    worst = np.inf
    for x1, x2 in STATES:
        _, w, r, rho = ctl.surface(x1, x2)
        v_up, v_down = use_choice(ctl.rise(w, r, rho)), use_choice(ctl.fall(w, r, rho))
        for h in members:
            worst = min(worst, r * _lower(h, v_up) + w - rho, -rho - r * _upper(h, v_down) - w)
    return worst


MODEL = OneLinkModel()
BOUNDS = HysteresisBounds()


@pytest.mark.parametrize(
    "ctl",
    [
        Theorem31SMC(MODEL, bounds=BOUNDS),
        Theorem31SMC(MODEL, bounds=BOUNDS, domain="bound"),
        Lemma31SMC(MODEL, bounds=BOUNDS),
        Theorem31SMC(
            OneLinkModel(phi="x2sqcos"),
            bounds=HysteresisBounds(ExtendedHysteresis(), 0.15, 0.35, "free"),
        ),
    ],
    ids=["theorem31", "theorem31-bound", "lemma31", "theorem31-free-outer"],
)
def test_sliding_condition_holds_for_every_parameter_set_in_the_box(ctl):
    """s ṡ < −η|s| for any admissible actuator state, any a_i and any hysteresis in the box."""
    members = _random_members(ctl.bounds, 20, seed=7)
    assert _sliding_margin(ctl, members) >= -1e-9


@pytest.mark.parametrize("family", ["backlash", "deadzone"])
def test_special_case_laws_satisfy_the_sliding_condition(family):
    general, special = _backlash_pair() if family == "backlash" else _deadzone_pair()
    members = _random_members(general.bounds, 20, seed=5)
    assert _sliding_margin(special, members) >= -1e-9


def test_without_margins_the_nominal_inverse_is_not_robust():
    """The check above can fail: v = v_e (Θ f dropped) violates it for some parameter set."""
    ctl = Theorem31SMC(MODEL, bounds=BOUNDS)
    members = _random_members(BOUNDS, 20, seed=7)
    assert _sliding_margin(ctl, members, use_choice=lambda c: c[3]) < -0.1


def test_segment_domain_lands_on_the_aimed_segment_for_every_parameter_set():
    """With the literal domains the command lies, for every member of the box, on the aimed
    segment of the rising (s < 0) / falling (s > 0) boundary."""
    ctl = Theorem31SMC(MODEL, bounds=BOUNDS)
    members = _random_members(BOUNDS, 12, seed=3)
    aims = set()
    for x1, x2 in STATES:
        _, w, r, rho = ctl.surface(x1, x2)
        for choice, start in ((ctl.rise(w, r, rho), -1e3), (ctl.fall(w, r, rho), 1e3)):
            v, seg = choice[0], Segment(choice[1])
            aims.add(seg)
            for h in members:
                ln = h.line(seg)
                assert ln.v_min - 1e-9 <= v <= ln.v_max + 1e-9
                assert h.output(v, h.initial_state(start)) == pytest.approx(ln.u_at(v), abs=1e-9)
    # The states cover the outer half-lines and the flat bottom/top segments.
    assert {Segment.OUTER_S, Segment.OUTER_I, Segment.BOTTOM, Segment.TOP} <= aims


def test_worst_case_corner_bounds_enclose_random_members():
    members = _random_members(BOUNDS, 200, seed=11)
    for k in (1, 2, 3, 4):
        vk = np.array([h.corners[f"P{k}"][0] for h in members])
        assert BOUNDS.v_min(k) - 1e-12 <= vk.min() and vk.max() <= BOUNDS.v_max(k) + 1e-12
        assert vk.max() - vk.min() > 0.3 * (BOUNDS.v_max(k) - BOUNDS.v_min(k))


def test_right_and_left_ranges_are_empty_for_the_stated_uncertainty():
    """The reason Theorem 3.1 (literal) never aims at r or l with 35 %/15 %."""
    assert BOUNDS.v_max(2) > BOUNDS.v_min(3)  # right: [v2^max, v3^min] empty
    assert BOUNDS.v_max(4) > BOUNDS.v_min(1)  # left: [v4^max, v1^min] empty
    small = HysteresisBounds(ExtendedHysteresis(), 0.05, 0.05)
    assert small.v_max(2) < small.v_min(3) and small.v_max(4) < small.v_min(1)


def test_margin_formulas():
    u_line = LineBound(Segment.TOP, "u", 0.7, 1.0, 0.1, 0.3)
    assert u_line.v_e(-2.0) == pytest.approx(-3.0 / 0.7)
    assert u_line.margin(-2.0, 0.5) == pytest.approx((0.5 + 0.3 + 0.1 * 2.0) / 0.6)
    v_line = LineBound(Segment.RIGHT, "v", 5.0, 1.0, 0.75, 0.35)
    assert v_line.v_e(2.0) == pytest.approx(1.4)
    assert v_line.margin(1.4, 0.5) == pytest.approx(0.35 + (0.5 + 0.75 * 0.4) / 4.25)
    assert not LineBound(Segment.TOP, "u", 0.0, 1.0, 0.0, 0.3).usable


def test_box_that_breaks_the_quadrilateral_is_refused():
    with pytest.raises(InvalidParameterError, match="quadrilateral"):
        HysteresisBounds(ExtendedHysteresis(), 0.15, 0.9)


def _backlash_pair(domain: str = "segment"):
    h = ExtendedHysteresis.backlash(slope=5.0, c_r=1.0, c_l=-1.0, u_max=1e3)
    b = HysteresisBounds(h, 0.15, 0.35, structure="backlash")
    general = Theorem31SMC(MODEL, lam=5.0, bounds=b, domain=domain)
    r, l_ = b.line(Segment.RIGHT), b.line(Segment.LEFT)
    special = BacklashSMC(
        MODEL, lam=5.0, slope=5.0, c_r=1.0, c_l=-1.0, rho_m=r.rho_m, rho_cr=r.rho_c, rho_cl=l_.rho_c
    )
    return general, special


def _deadzone_pair():
    h = ExtendedHysteresis.dead_zone(m_s=5.0, m_i=8.0, c_r=1.0, c_l=-1.0)
    b = HysteresisBounds(h, 0.15, 0.35)
    general = Theorem31SMC(MODEL, lam=5.0, bounds=b)
    r, l_ = b.line(Segment.RIGHT), b.line(Segment.LEFT)
    special = DeadZoneSMC(
        MODEL, lam=5.0, m_r=5.0, m_l=8.0, c_r=1.0, c_l=-1.0, rho_mr=r.rho_m, rho_ml=l_.rho_m,
        rho_cr=r.rho_c, rho_cl=l_.rho_c,
    )  # fmt: skip
    return general, special


@pytest.mark.parametrize("pair", [_backlash_pair, _deadzone_pair], ids=["backlash", "deadzone"])
def test_special_case_controllers_match_theorem31(pair):
    general, special = pair()
    states = np.vstack([STATES, [[0.0, 0.0], [1e-3, -2e-3], [40.0, 0.0]]])
    seen_up, seen_down = set(), set()
    for i, (x1, x2) in enumerate(states):
        a = general.step(0.0, np.array([x1, x2]), np.zeros(0))
        b = special.step(0.0, np.array([x1, x2]), np.zeros(0))
        np.testing.assert_allclose(a.u, b.u, rtol=1e-12, atol=1e-12, err_msg=f"state {i}")
        names = general.internal_names
        for key in ("v_rise", "v_fall", "seg_rise", "seg_fall"):
            j = names.index(key)
            assert a.internals[j] == pytest.approx(b.internals[j], rel=1e-12, abs=1e-12)
        seen_up.add(int(a.internals[names.index("seg_rise")]))
        seen_down.add(int(a.internals[names.index("seg_fall")]))
    if pair is _backlash_pair:  # backlash: only the right/left lines are ever used
        assert seen_up == {int(Segment.RIGHT)} and seen_down == {int(Segment.LEFT)}
    else:  # dead zone: both outer half-lines on each side (negative/positive u suffices)
        assert seen_up == seen_down == {int(Segment.OUTER_S), int(Segment.OUTER_I)}


def test_boundary_layer_blends_the_one_sided_laws():
    ctl = Theorem31SMC(MODEL, epsilon=0.1, bounds=BOUNDS)
    names = ctl.internal_names
    x1 = 0.002  # s = 7·0.002 = 0.014 inside the layer: σ = 0.14
    out = ctl.step(0.0, np.array([x1, 0.0]), np.zeros(0)).internals
    sigma = out[names.index("sigma")]
    v_up, v_dn = out[names.index("v_rise")], out[names.index("v_fall")]
    assert sigma == pytest.approx(0.14)
    assert out[names.index("v")] == pytest.approx(
        0.5 * (1 - sigma) * v_up + 0.5 * (1 + sigma) * v_dn
    )
    outside = ctl.step(0.0, np.array([0.5, 0.0]), np.zeros(0)).internals
    assert outside[names.index("v")] == outside[names.index("v_fall")]


def test_controllers_are_pure_and_validate():
    ctl = Theorem31SMC(MODEL, bounds=BOUNDS)
    y, st = np.array([0.3, -0.2]), np.zeros(0)
    first = ctl.step(0.0, y, st)
    np.testing.assert_array_equal(ctl.step(0.0, y, st).internals, first.internals)
    with pytest.raises(InvalidParameterError, match="lambda"):
        Theorem31SMC(MODEL, lam=0.0)
    with pytest.raises(InvalidParameterError, match="eta"):
        Theorem31SMC(MODEL, eta=0.0)
    with pytest.raises(InvalidParameterError, match="tied"):
        HysteresisBounds(ExtendedHysteresis(m_s=4.0))


def test_controllers_do_not_import_mujoco_or_rerun():
    code = "import sys, controllers.smc; print('mujoco' in sys.modules or 'rerun' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"

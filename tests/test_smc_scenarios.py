"""smc.* scenarios end to end: convergence at every worst-case corner, aimed segments reached,
boundary-layer smoothing, special-case controllers in closed loop, runner outputs."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from flexbed import scenarios
from flexbed.overrides import apply_overrides
from flexbed.runner import evaluate, run_scenario
from flexbed.scenarios.smc import CORNERS, HYST_CORNERS, PLANT_CORNERS, Perturbation, SMCParams

REQUIRED = (
    "x1_final",
    "x2_final",
    "time_to_band",
    "v_sign_changes_per_step",
    "u_peak_to_peak_last_1s",
    "fraction_interior",
    "fraction_quad_edge",
    "fraction_outer",
    "fraction_target_hit",
)


def _metrics(name: str, seed: int = 0, **overrides) -> dict:
    ev = evaluate(name, {k: str(v) for k, v in overrides.items()}, seed=seed, duration=3.0)
    assert ev.status == "ok", ev.error
    return ev.metrics


def test_corner_names_are_the_literal_choices():
    import typing

    assert set(typing.get_args(Perturbation)) == {"nominal", "random", *CORNERS}
    assert len(CORNERS) == len(HYST_CORNERS) * len(PLANT_CORNERS) == 8


@pytest.mark.parametrize("perturbation", ["nominal", *CORNERS])
@pytest.mark.parametrize("name", ["smc.fig3", "smc.fig4_nobl"])
def test_theorem31_converges_at_every_worst_case_corner(name, perturbation):
    m = _metrics(name, perturbation=perturbation)
    assert m["time_to_band"] is not None and m["time_to_band"] < 2.0
    assert abs(m["x1_final"]) < 1e-2 and abs(m["x2_final"]) < 0.05
    # Sliding outside the boundary layer lands on the segment aimed at.
    assert m["fraction_target_hit"] >= 0.99


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_random_draws_converge_and_are_seeded(seed):
    a = _metrics("smc.fig4_bl", seed=seed, perturbation="random")
    b = _metrics("smc.fig4_bl", seed=seed, perturbation="random")
    assert a == b
    assert a["time_to_band"] is not None and abs(a["x1_final"]) < 1e-2
    other = _metrics("smc.fig4_bl", seed=seed + 10, perturbation="random")
    assert other["actual_c_r"] != a["actual_c_r"]
    assert abs(a["actual_c_r"] - 1.0) <= 0.35 and abs(a["actual_m_t"] - 0.7) <= 0.15 * 0.7
    assert abs(a["actual_a3"] / 34.335 - 1.0) <= 0.25


def test_boundary_layer_cuts_chattering():
    bl, nobl = _metrics("smc.fig4_bl"), _metrics("smc.fig4_nobl")
    assert nobl["v_sign_changes_per_step"] > 0.3
    assert bl["v_sign_changes_per_step"] < 0.01 * nobl["v_sign_changes_per_step"]
    assert bl["u_peak_to_peak_last_1s"] < 0.05 < 1.0 < nobl["u_peak_to_peak_last_1s"]


def test_without_boundary_layer_the_interior_is_avoided():
    m = _metrics("smc.fig4_nobl")
    assert m["fraction_interior"] < 0.01 and m["fraction_outer"] > 0.9


def test_lemma31_works_only_on_the_outer_half_lines():
    m = _metrics("smc.fig4_nobl", controller="lemma31", perturbation="wide_aminus")
    assert m["fraction_outer"] == 1.0 and abs(m["x1_final"]) < 1e-2


def test_classic_smc_ignoring_the_hysteresis_misses_the_band():
    m = _metrics("smc.fig4_bl", controller="classic")
    assert m["time_to_band"] is None and m["fraction_target_hit"] is None


@pytest.mark.parametrize("family", ["backlash", "deadzone"])
def test_special_case_controller_equals_theorem31_in_closed_loop(family):
    """Same plant, same draws: the special-case law and Theorem 3.1 give the same run."""
    general = _metrics("smc.fig4_nobl", hysteresis=family, perturbation="down_aplus")
    special = _metrics(
        "smc.fig4_nobl", hysteresis=family, controller=family, perturbation="down_aplus"
    )
    for key in ("x1_final", "x2_final", "v_sign_changes_per_step", "u_peak_to_peak_last_1s"):
        assert special[key] == pytest.approx(general[key], rel=1e-9, abs=1e-12), key
    assert abs(general["x1_final"]) < 1e-2


def test_special_controller_needs_its_hysteresis():
    with pytest.raises(Exception, match="hysteresis=backlash"):
        apply_overrides(SMCParams(), {"controller": "backlash"})


def test_lambda_override_under_its_field_name():
    p = apply_overrides(scenarios.get("smc.fig3").defaults, {"lambda_": "5", "epsilon": "0"})
    assert p.lambda_ == 5.0 and p.epsilon == 0.0


def test_lambda_override_by_the_papers_name():
    p = apply_overrides(scenarios.get("smc.fig3").defaults, {"lambda": "5"})
    assert p.lambda_ == 5.0


def test_scenarios_registered_with_the_papers_settings():
    fig3, bl, nobl = (
        scenarios.get(n).defaults for n in ("smc.fig3", "smc.fig4_bl", "smc.fig4_nobl")
    )
    assert (fig3.lambda_, fig3.epsilon, fig3.controller) == (7.0, 0.05, "theorem31")
    assert (bl.lambda_, bl.epsilon) == (5.0, 0.05)
    assert (nobl.lambda_, nobl.epsilon) == (5.0, 0.0)
    assert scenarios.get("smc.fig3").uncertainty.corners["wide_aplus"] == {
        "perturbation": "wide_aplus"
    }


def test_run_writes_metrics_and_the_figure(tmp_path):
    result = run_scenario("smc.fig3", {"plant_term": "x2sqcos"}, out_dir=tmp_path, duration=2.0)
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert set(REQUIRED) <= set(metrics)
    assert (tmp_path / "smc_overview.png").stat().st_size > 10_000
    run = json.loads((tmp_path / "run.json").read_text())
    assert run["parameters"]["plant_term"] == "x2sqcos"
    assert result.status == "ok" and np.isfinite(metrics["x1_final"])
    assert dataclasses.asdict(SMCParams()).keys() == run["parameters"].keys()

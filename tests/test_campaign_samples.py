"""A campaign's sample is the run of that sample alone: the rows of a 2-worker campaign equal
fresh in-process runs of each sample bit for bit, and the compiled and Python backends give
byte-identical tables."""

from __future__ import annotations

from flexbed.runner import evaluate
from flexbed.studies.campaign import CampaignSpec, run_campaign


def _spec(backend: str) -> CampaignSpec:
    # 8 corners + 2 random draws of 300 steps each: seconds, not minutes
    return CampaignSpec("smc.fig3", 2, seed=3, overrides=(("backend", backend),), duration=0.3)


def test_campaign_rows_equal_fresh_runs_and_backends_give_the_same_table(tmp_path):
    spec = _spec("compiled")
    result = run_campaign(spec, tmp_path / "compiled", workers=2, plots=False)
    assert result.complete and len(result.rows) == 10
    assert {r["status"] for r in result.rows} == {"ok"}
    base = dict(spec.overrides)
    for sample, row in zip(spec.plan(), result.rows, strict=True):
        alone = evaluate(spec.scenario, {**base, **sample.overrides}, seed=sample.seed,
                         duration=spec.duration)  # fmt: skip
        assert row["metrics"] == alone.metrics, sample  # exact float equality
        assert row["metrics"]["x1_final"] != 0.0  # a metric that could differ
    run_campaign(_spec("python"), tmp_path / "python", workers=1, plots=False)
    table = (tmp_path / "compiled" / "results.csv").read_text()
    assert table == (tmp_path / "python" / "results.csv").read_text()
    assert len(set(table.splitlines())) == 11  # a header and ten distinct rows

"""Progress bars (tqdm) of bench, campaign/sweep and the identification multistarts: shown on a
terminal, quiet when stderr is not a TTY (so logs and pipes stay one line per message)."""

from __future__ import annotations

import sys

import pytest


@pytest.fixture
def tty(monkeypatch):
    """stderr reports a terminal (tqdm writes its bar to it)."""
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True, raising=False)


def _fake_bench(name, steps):
    return {"scenario": name}


def test_bench_shows_progress_on_a_terminal_only(tmp_path, monkeypatch, capsys, request):
    from flexbed.studies import bench

    monkeypatch.setattr(bench, "bench_scenario", _fake_bench)
    bench.run_bench(tmp_path / "a", ["joint.pd", "joint.sine"], steps=10)
    assert capsys.readouterr().err == ""
    request.getfixturevalue("tty")
    bench.run_bench(tmp_path / "b", ["joint.pd", "joint.sine"], steps=10)
    err = capsys.readouterr().err
    assert "/2 [" in err and "joint.sine" in err  # one bar over the two scenarios


def test_identify_multistarts_show_progress_on_a_terminal_only(monkeypatch):
    from flexbed.analysis.identify.fit import _progress

    assert _progress([1, 2], "dahl").disable
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True, raising=False)
    bar = _progress([1, 2], "dahl")
    assert not bar.disable and bar.desc.startswith("fitting dahl") and bar.total == 2
    bar.close()


def test_campaign_shows_progress_on_a_terminal_only(tmp_path, capsys, request):
    from flexbed.studies.campaign import CampaignSpec, run_campaign

    spec = CampaignSpec("vts.hyst_grav", 1, corners=False, duration=0.002)
    run_campaign(spec, tmp_path / "a", workers=1, progress=True, plots=False)
    assert capsys.readouterr().err == ""
    request.getfixturevalue("tty")
    run_campaign(spec, tmp_path / "b", workers=1, progress=True, plots=False)
    err = capsys.readouterr().err
    assert "1/1" in err and "sample" in err

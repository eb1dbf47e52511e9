"""The benchmark's output directory follows the run-directory rule (docs/errors.md §5): its own
marker (``benchmark.json``), resume of the same benchmark only, ``--overwrite`` of its own
files only, ``flexbed run --overwrite`` refusing it, and a failure that says where it
stopped and leaves that state recorded."""

from __future__ import annotations

import json

from flexbed.cli import main
from flexbed.studies.benchmark import MARKER, _identity, _write_marker


def _one_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    return err[0]


def _earlier_benchmark(out, quick=True):
    """The files a finished quick benchmark leaves (its marker and results)."""
    out.mkdir()
    _write_marker(out, _identity(quick, ()), status="complete", files=["results.json"])
    (out / "results.json").write_text('{"suite_version": "2"}\n')
    (out / "campaigns").mkdir()


def test_flexbed_run_overwrite_refuses_a_benchmark_directory(tmp_path, capsys):
    out = tmp_path / "bench"
    _earlier_benchmark(out)
    assert main(["run", "vts.hyst_grav", "--out", str(out), "--overwrite"]) == 2
    assert "not a flexbed run's" in _one_line(capsys)
    assert sorted(p.name for p in out.iterdir()) == ["benchmark.json", "campaigns", "results.json"]


def test_benchmark_overwrite_refuses_a_foreign_file_and_deletes_nothing(tmp_path, capsys):
    out = tmp_path / "bench"
    _earlier_benchmark(out)
    (out / "notes.txt").write_text("keep me")
    assert main(["benchmark", "--out", str(out), "--quick", "--overwrite"]) == 2
    assert "not a flexbed benchmark's (notes.txt)" in _one_line(capsys)
    assert (out / "results.json").exists() and (out / "notes.txt").read_text() == "keep me"


def test_another_benchmark_in_the_directory_is_refused_without_overwrite(tmp_path, capsys):
    """An earlier full benchmark is not resumed by a --quick one (nor a run.json of a run)."""
    out = tmp_path / "bench"
    _earlier_benchmark(out, quick=False)
    assert main(["benchmark", "--out", str(out), "--quick"]) == 2
    assert "already holds files" in _one_line(capsys)
    assert json.loads((out / MARKER).read_text())["status"] == "complete"


def test_a_failed_benchmark_says_where_it_stopped_and_records_it(tmp_path, capsys):
    """The same benchmark resumes (its marker matches), but its first campaign's directory
    holds a file that is not a campaign's: the campaign refuses, and the benchmark stops
    there — exit 1, one line naming the campaign and benchmark.json, which says failed."""
    out = tmp_path / "bench"
    out.mkdir()
    _write_marker(out, _identity(True, ()), status="running", campaigns_complete=[])
    first = out / "campaigns" / "vts.hyst_grav"
    first.mkdir(parents=True)
    (first / "notes.txt").write_text("not a campaign's")
    assert main(["benchmark", "--out", str(out), "--quick", "--workers", "1"]) == 1
    line = _one_line(capsys)
    assert "benchmark stopped in campaign vts.hyst_grav (0 of 3 campaigns complete)" in line
    assert str(out / MARKER) in line and "rerun the same command to resume" in line
    record = json.loads((out / MARKER).read_text())
    assert record["status"] == "failed" and record["stopped_in"] == "campaign vts.hyst_grav"
    assert "already holds files" in record["error"]
    assert not (out / "results.json").exists()

"""A small real sweep on a Dask LocalCluster: table (CSV and Parquet read back), a case that
fails kept as a row, resume (nothing recomputed), and a partial resume on an existing
cluster given by its address.

Grid: weight 40, 80 N x duration 1.0, 0.3 s of the baseline lift. The 80 N lift in 0.3 s
cannot be done within the torque limits (IPOPT: infeasible), the other three converge.
"""

from __future__ import annotations

import csv
import json
import logging

import pyarrow.parquet as pq
import pytest
from dask.distributed import LocalCluster

from deliversim.cli import main

ARGS = ["--weight", "40,80", "--duration", "1.0,0.3"]


def read_csv(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


@pytest.fixture(scope="module")
def first(tmp_path_factory):
    out = tmp_path_factory.mktemp("sweep") / "s"
    rc = main(["sweep", *ARGS, "--out", str(out), "--workers", "2", "--quiet"])
    return out, rc


def test_table_has_every_case_with_its_status(first):
    out, rc = first
    assert rc == 1  # not every case converged; everything is written all the same
    rows = read_csv(out / "results.csv")
    assert [(float(r["weight"]), float(r["duration"])) for r in rows] == [(40, 1.0), (40, 0.3), (80, 1.0), (80, 0.3)]
    assert [r["status"] for r in rows] == ["converged", "converged", "converged", "failed"]
    bad = rows[3]
    assert "solve failed" in bad["error"] and int(bad["iterations"]) > 0 and float(bad["max_violation"]) > 1e-6
    assert bad["peak_spine_Nm"] == "" and bad["lifting_index"] == ""  # no result made up for a failure
    ok = rows[:3]
    for r in ok:
        assert r["solver_status"] == "Solve_Succeeded" and float(r["max_violation"]) < 1e-6
        assert float(r["peak_spine_Nm"]) > 50 and float(r["spine_integral_Nms"]) > 0
    # NIOSH by hand: RWL = 23 * 25/50 * (1 - 0.003*45) * (0.82 + 4.5/70) kg; LI = (weight / g) / RWL.
    rwl = 23 * 0.5 * (1 - 0.003 * 45) * (0.82 + 4.5 / 70)
    for r in ok:
        assert float(r["rwl_kg"]) == pytest.approx(rwl, rel=1e-6)
        assert float(r["lifting_index"]) == pytest.approx(float(r["weight"]) / 9.81 / rwl, rel=1e-6)
    # More weight, more spine moment (same duration); a faster lift needs more (same weight).
    assert float(rows[2]["peak_spine_Nm"]) > float(rows[0]["peak_spine_Nm"])
    assert float(rows[1]["peak_spine_Nm"]) > float(rows[0]["peak_spine_Nm"])
    # Each worker process builds the problem once: one build per worker that ran a case.
    builds = [r for r in rows if float(r["build_time_s"]) > 0]
    assert len(builds) == len({r["worker_pid"] for r in rows}) <= 2
    assert all(float(r["build_time_s"]) > 0.01 for r in builds)  # a real build (0.1-0.5 s), not a lookup


def test_parquet_matches_csv(first):
    out, _ = first
    table = pq.read_table(out / "results.parquet").to_pylist()
    rows = read_csv(out / "results.csv")
    assert len(table) == len(rows) == 4
    assert list(table[0]) == list(rows[0])  # same columns, same order
    for t, c in zip(table, rows, strict=True):
        assert t["case_id"] == c["case_id"] and t["status"] == c["status"]
        for k in ("weight", "peak_spine_Nm", "lifting_index", "iterations"):
            assert (t[k] is None) == (c[k] == "")
            if t[k] is not None:
                assert t[k] == float(c[k])


def test_summary_counts_and_figures(first):
    out, _ = first
    s = json.loads((out / "sweep_summary.json").read_text())
    assert s["counts"] == {"converged": 3, "failed": 1, "invalid": 0, "error": 0}
    assert s["computed_now"] == 4 and s["reused"] == 0
    assert [c["status"] for c in s["not_converged"]] == ["failed"]
    assert (s["not_converged"][0]["weight"], s["not_converged"][0]["duration"]) == (80.0, 0.3)
    assert s["cases_per_minute"] > 0 and s["build_count"] >= 1
    assert "LocalCluster (2 worker processes" in s["scheduler"]
    assert sorted(s["files"]["figures"]) == ["figures/sweep_duration.png", "figures/sweep_weight.png"]
    for f in s["files"]["figures"]:
        assert (out / f).read_bytes()[:4] == b"\x89PNG"
    assert len(list((out / "cases").glob("*.json"))) == 4


def test_resume_computes_nothing_and_reproduces_the_table(first, capsys):
    out, _ = first
    before = (out / "results.csv").read_bytes()
    capsys.readouterr()
    # The resolved config names the same grid: every case is found finished.
    assert main(["sweep", "--config", str(out / "resolved_config.toml"), "--out", str(out), "--quiet"]) == 1
    printed = capsys.readouterr().out
    assert "computed 0, reused 4" in printed and "failed: " in printed
    s = json.loads((out / "sweep_summary.json").read_text())
    assert s["computed_now"] == 0 and s["reused"] == 4 and s["counts"]["failed"] == 1
    assert (out / "results.csv").read_bytes() == before


def test_partial_resume_on_an_existing_cluster(first):
    out, _ = first
    rows = read_csv(out / "results.csv")
    gone = rows[2]  # 80 N in 1.0 s
    (out / "cases" / f"{gone['case_id']}.json").unlink()
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None,
                      silence_logs=logging.ERROR) as cluster:
        assert main(["sweep", *ARGS, "--out", str(out), "--scheduler", cluster.scheduler_address, "--quiet"]) == 1
    s = json.loads((out / "sweep_summary.json").read_text())
    assert s["computed_now"] == 1 and s["reused"] == 3
    assert s["scheduler"].startswith(f"scheduler {cluster.scheduler_address}")
    again = read_csv(out / "results.csv")
    assert [r["case_id"] for r in again] == [r["case_id"] for r in rows]
    redo = again[2]
    assert redo["status"] == "converged" and redo["iterations"] == gone["iterations"]
    # The same solve in another process: IPOPT is deterministic.
    for k in ("peak_spine_Nm", "peak_knee_r_Nm", "lifting_index", "objective"):
        assert float(redo[k]) == pytest.approx(float(gone[k]), rel=1e-9)
    assert redo["worker_pid"] != gone["worker_pid"]

"""validation.json, the GRF figure, and `deliversim validate RUN_DIR` (good and bad input)."""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from deliversim.model.skeleton import load_skeleton
from deliversim.motion.fixtures import arm_raise
from deliversim.motion.io import write_json, write_trajectory_csv
from deliversim.validate import ValidationInputError, validate_motion

REQUIRED = {
    "inverse": ("tau_rel_err", "root_residual"),
    "forward": ("grf_rmse_bw", "tracking_rmse_deg", "feedback_share", "upright", "cop_inside_share",
                "open_loop_upright_s"),
}
ARM_ONLY = {"shoulder": -0.9, "elbow": -0.6}
CLI = Path(sys.executable).with_name("deliversim")


@pytest.fixture(scope="module")
def skel():
    return load_skeleton()


@pytest.fixture(scope="module")
def two_phase(skel):
    """One arm raise, its second half labelled 'hold', so the report has two phases."""
    m = arm_raise(skel, duration=1.0, amplitude=ARM_ONLY)
    phase = np.where(m.time < 0.5 - 1e-9, "lift", "hold")
    return dataclasses.replace(m, phase=phase)


def _assert_required(block: dict):
    for part, keys in REQUIRED.items():
        for k in keys:
            assert k in block[part], f"{part}.{k} missing"
    for side in ("r", "l"):
        assert set(block["forward"]["grf_rmse_bw"][side]) == {"y", "z"}
    assert isinstance(block["forward"]["upright"], bool)


def test_report_overall_and_per_phase(two_phase, tmp_path):
    report = validate_motion(two_phase, out_dir=tmp_path)
    _assert_required(report["overall"])
    assert list(report["phases"]) == ["lift", "hold"]
    for p in report["phases"].values():
        _assert_required(p)
    assert report["phases"]["lift"]["t_end"] == pytest.approx(0.49)
    assert report["phases"]["hold"]["t_start"] == pytest.approx(0.5)
    assert report["passed"], [c for c in report["checks"] if not c["passed"]]
    # The phases split the open-loop time: upright through all of 'lift', falls during 'hold'.
    ol = report["overall"]["forward"]["open_loop_upright_s"]
    assert report["phases"]["lift"]["forward"]["open_loop_upright_s"] == pytest.approx(0.49)
    assert report["phases"]["hold"]["forward"]["open_loop_upright_s"] == pytest.approx(ol - 0.5, abs=2e-3)
    on_disk = json.loads((tmp_path / "validation.json").read_text())
    assert on_disk["overall"]["inverse"]["tau_rel_err"] == report["overall"]["inverse"]["tau_rel_err"]
    assert (tmp_path / "figures" / "validation_grf.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not list(tmp_path.rglob(".*.tmp"))


def test_report_checks_fail_for_corrupted_torques(skel):
    m = arm_raise(skel, duration=1.0, amplitude=ARM_ONLY)
    tau = m.tau.copy()
    tau[:, 3:] *= 0.8
    report = validate_motion(dataclasses.replace(m, tau=tau), open_loop=False)
    failed = {c["name"] for c in report["checks"] if not c["passed"]}
    assert "inverse.tau_rel_err" in failed and not report["passed"]
    assert "open_loop_upright_s" not in report["overall"]["forward"]


def test_unreplayable_motion_is_refused(skel, tmp_path):
    m = arm_raise(skel, duration=0.2)
    q = m.q.copy()
    q[3, 4] = np.nan
    with pytest.raises(ValidationInputError, match="NaN"):
        validate_motion(dataclasses.replace(m, q=q), out_dir=tmp_path)
    with pytest.raises(ValidationInputError, match="increase"):
        validate_motion(dataclasses.replace(m, time=m.time[::-1].copy()), out_dir=tmp_path)
    assert not list(tmp_path.iterdir())


def _run(*args) -> subprocess.CompletedProcess:
    return subprocess.run([str(CLI), *map(str, args)], capture_output=True, text=True, timeout=120)


def _run_dir(skel, path: Path) -> Path:
    path.mkdir()
    motion = arm_raise(skel, duration=1.0, amplitude=ARM_ONLY)
    write_trajectory_csv(motion, path / "trajectory.csv")
    write_json({"inputs": {"fixture": "arm_raise"}, "body_mass": skel.total_mass}, path / "summary.json")
    (path / "figures").mkdir()
    (path / "figures" / "joint_angles.png").write_bytes(b"not touched")
    return path


def test_cli_validate_writes_report_and_keeps_other_files(skel, tmp_path):
    run = _run_dir(skel, tmp_path / "run")
    res = _run("validate", run)
    assert res.returncode == 0, res.stderr
    assert "checks: all passed" in res.stdout
    report = json.loads((run / "validation.json").read_text())
    _assert_required(report["overall"])
    _assert_required(report["phases"]["lift"])
    assert report["overall"]["inverse"]["tau_rel_err"] < 1e-6  # the CSV round trip is exact
    assert (run / "figures" / "validation_grf.png").stat().st_size > 10_000
    assert (run / "figures" / "joint_angles.png").read_bytes() == b"not touched"
    assert sorted(p.name for p in run.iterdir()) == ["figures", "summary.json", "trajectory.csv", "validation.json"]


def _listing(root: Path) -> list[str]:
    return sorted(str(p.relative_to(root)) for p in root.rglob("*"))


@pytest.mark.parametrize("command", ["validate", "figures"])
@pytest.mark.parametrize("case", ["missing", "no_csv", "garbage", "bad_number", "nan", "one_row"])
def test_cli_validate_bad_input(skel, tmp_path, case, command):
    run = tmp_path / "run"
    if case == "missing":
        target = tmp_path / "nowhere"
    else:
        run.mkdir()
        target = run
        good = tmp_path / "good.csv"
        write_trajectory_csv(arm_raise(skel, duration=0.1), good)
        lines = good.read_text().splitlines()
        if case == "garbage":
            (run / "trajectory.csv").write_text("this is,not\na trajectory\n")
        elif case == "bad_number":
            cells = lines[3].split(",")
            cells[5] = "abc"
            (run / "trajectory.csv").write_text("\n".join([*lines[:3], ",".join(cells), *lines[4:]]) + "\n")
        elif case == "nan":
            cells = lines[3].split(",")
            cells[5] = "nan"
            (run / "trajectory.csv").write_text("\n".join([*lines[:3], ",".join(cells), *lines[4:]]) + "\n")
        elif case == "one_row":
            (run / "trajectory.csv").write_text("\n".join(lines[:2]) + "\n")
    before = _listing(tmp_path)
    res = _run(command, target)
    assert res.returncode == 2
    err = res.stderr.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("deliversim: error: "), res.stderr
    assert "Traceback" not in res.stderr
    assert _listing(tmp_path) == before  # nothing written

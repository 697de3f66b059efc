"""The LQR forward replay of a lift and of the default delivery: per-phase metrics in the
report, the feedback-scale bisection, the contact offset, and the exit status of --validate."""

from __future__ import annotations

import dataclasses
import json

import pytest

from deliversim.cli import main
from deliversim.jobs import validation_exit
from deliversim.model.skeleton import ACTUATED_DOFS, DOF_NAMES
from deliversim.tasks.lift import solve_lift
from deliversim.tasks.settings import LiftSettings
from deliversim.validate import validate_motion
from deliversim.validate.report import failed_checks

JOINTS = [DOF_NAMES[i] for i in ACTUATED_DOFS]


@pytest.fixture(scope="module")
def lift(skeleton):
    return solve_lift(skeleton, LiftSettings()).motion


@pytest.fixture(scope="module")
def report(lift):
    return validate_motion(lift)


def test_lift_passes_with_light_lqr_feedback(report):
    assert report["passed"], failed_checks(report)
    fwd = report["phases"]["lift"]["forward"]
    assert fwd["upright"] and fwd["feedback_share"] <= 0.20
    assert fwd["grf_rmse_bw"]["r"]["z"] <= 0.10 and fwd["grf_rmse_bw"]["l"]["z"] <= 0.10
    assert set(fwd["feedback_share_per_joint"]) == set(JOINTS)
    for j in JOINTS:
        share = fwd["feedback_share_per_joint"][j]
        assert share["rms"] is not None and share["rms"] >= 0.0 and share["peak"] >= 0.0
    assert 0.0 < fwd["min_feedback_scale"] <= 1.0  # the open loop falls; some feedback suffices
    assert fwd["open_loop_upright_s"] < report["phases"]["lift"]["t_end"]
    assert 0 <= fwd["torque_limit_exceed_share"] <= 1 and fwd["tracking_rmse_deg"] < 2.0


def test_report_holds_offset_root_residual_and_timing(report):
    assert 0.0 < report["settings"]["contact_offset_m"] < 0.005
    contact = report["phases"]["lift"]["contact"]
    assert set(contact["root_residual_rms_bw"]) == {"global_y_N", "global_z_N", "global_rot_Nm"}
    assert 0.0 <= contact["contact_agreement"] <= 1.0
    tm = report["timing"]
    assert tm["gains_s"] > 0 and tm["forward_s"] > 0 and tm["forward_realtime_factor"] > 1


def test_scaled_torques_fail_the_checks_and_exit_1(lift, tmp_path, capsys):
    """80 % of the torques: the feedback carries a fifth, the share check fails, and a run
    folder's --validate exit status says so on its last line."""
    tau = lift.tau.copy()
    tau[:, 3:] *= 0.8
    bad = validate_motion(dataclasses.replace(lift, tau=tau), out_dir=tmp_path)
    assert "lift.forward.feedback_share" in failed_checks(bad)
    assert validation_exit(tmp_path, validate=True) == 1
    last = capsys.readouterr().out.strip().splitlines()[-1]
    assert last.startswith("validation FAILED") and "lift.forward.feedback_share" in last
    assert validation_exit(tmp_path, validate=False) == 0


@pytest.mark.slow
def test_default_delivery_replays_with_per_phase_metrics_and_exit_status(tmp_path, capsys):
    """The README's main job: exit 1 while a check fails, the folder written, the last line
    naming the failed checks (the walking does not hold up yet: see docs/findings)."""
    out = tmp_path / "run"
    rc = main(["deliver", "--out", str(out), "--quiet", "--validate"])
    lines = capsys.readouterr().out.strip().splitlines()
    report = json.loads((out / "validation.json").read_text())
    assert (out / "summary.json").is_file() and (out / "trajectory.csv").is_file()
    assert set(report["phases"]) == {"lift", "transition_1", "carry", "transition_2", "unload"}
    assert report["phases"]["lift"]["forward"]["upright"]
    assert report["phases"]["lift"]["forward"]["feedback_share"] <= 0.20
    failed = failed_checks(report)
    assert rc == (1 if failed else 0)
    if failed:
        assert lines[-1].startswith("validation FAILED") and all(f in lines[-1] for f in failed)

"""`deliversim lift` and `deliversim unload` end to end: the run folder (output contract),
bad input (exit 2, one line, nothing written) and a failed solve (exit 1, nothing written).

Each command loads its own Skeleton, so every solving call below builds the lift NLP once
(~5 s) before its ~1 s solve.
"""

from __future__ import annotations

import csv
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from deliversim.cli import main
from deliversim.model.skeleton import DOF_NAMES
from deliversim.motion.io import trajectory_columns
from deliversim.tasks.settings import UNLOAD_DEFAULTS

CONTRACT = (
    ["time", "phase"]
    + [f"{p}_{d}" for p in ("q", "qd", "qdd", "tau") for d in DOF_NAMES]
    + ["grf_r_y", "grf_r_z", "grf_l_y", "grf_l_z", "cop_r_y", "cop_l_y", "box_y", "box_z"]
)
FIGURES = ("motion.png", "joint_angles.png", "joint_torques.png", "grf.png")
PHASE_KEYS = ("status", "success", "iterations", "wall_time_s", "objective", "max_constraint_violation",
              "duration_s", "peak_torques")
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _rows(path: Path) -> tuple[list[str], list[dict]]:
    with open(path, newline="") as fh:
        reader = csv.DictReader(fh)
        return list(reader.fieldnames), list(reader)


def _col(rows, name) -> np.ndarray:
    return np.array([float(r[name]) for r in rows])


def _check_run_folder(out: Path, phase: str, start, end, weight: float) -> dict:
    """The output contract of a one-phase run; returns summary.json."""
    cols, rows = _rows(out / "trajectory.csv")
    assert cols[: len(CONTRACT)] == CONTRACT and cols == trajectory_columns()
    # a uniform 200 Hz grid evaluated from the solution (tasks/dense.py)
    assert len(rows) == 201 and {r["phase"] for r in rows} == {phase}
    t = _col(rows, "time")
    assert t[0] == 0.0 and t[-1] == pytest.approx(1.0) and np.allclose(np.diff(t), 0.005, atol=1e-6)
    box = np.stack([_col(rows, "box_y"), _col(rows, "box_z")], axis=1)
    assert np.abs(box[0] - start).max() < 1e-3 and np.abs(box[-1] - end).max() < 1e-3
    # root residual: 0 at the optimisation's samples, within 3 % of body weight between them
    residual = np.abs(np.stack([_col(rows, "tau_global_y"), _col(rows, "tau_global_z")])).max()
    assert residual < 0.03 * 80.0 * 9.81
    for s in ("r", "l"):  # both feet loaded; CoP between heel (-0.05 m) and toe tip (0.19 m)
        cop = _col(rows, f"cop_{s}_y")
        assert np.all(cop >= -0.05 - 1e-9) and np.all(cop <= 0.19 + 1e-9)
    assert np.abs([_col(rows, f"qd_{d}")[[0, -1]] for d in DOF_NAMES]).max() < 1e-9  # at rest at both ends
    summary = json.loads((out / "summary.json").read_text())
    ph = summary["phases"][phase]
    assert all(k in ph for k in PHASE_KEYS)
    assert ph["status"] == "Solve_Succeeded" and ph["success"] is True and summary["all_converged"] is True
    assert ph["iterations"] > 0 and ph["wall_time_s"] > 0 and ph["max_constraint_violation"] <= 1e-6
    assert ph["duration_s"] == 1.0 and ph["objective"] > 0
    assert set(ph["peak_torques"]) == set(DOF_NAMES)
    tau_spine = _col(rows, "tau_spine")
    assert ph["peak_torques"]["spine"] == pytest.approx(np.abs(tau_spine).max(), rel=1e-12)
    assert summary["inputs"]["weight"] == weight and summary["box_mass_kg"] == pytest.approx(weight / 9.81, rel=1e-3)
    assert summary["body_mass_kg"] == pytest.approx(80.0)
    assert summary["max_root_residual_N"] == pytest.approx(residual, rel=1e-9)
    assert summary["output_rate_Hz"] == pytest.approx(200.0)
    for f in FIGURES:
        data = (out / "figures" / f).read_bytes()
        assert data[:8] == PNG_MAGIC and len(data) > 20_000, f  # a real picture, not an empty canvas
    assert not [p for p in out.iterdir() if p.name.startswith(".")]  # no temporary leftovers
    return summary


def test_lift_writes_the_run_folder_and_validation(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("DELIVERSIM_SEEDS", "0")  # a real solve from the guess, not the stored seed
    out = tmp_path / "run"
    rc = main(["lift", "--out", str(out), "--quiet", "--validate"])
    stdout = capsys.readouterr().out
    assert rc == 0
    summary = _check_run_folder(out, "lift", [0.5, 0.3], [0.2, 1.0], 80.0)
    assert "lift: Solve_Succeeded" in stdout and str(out) in stdout
    report = json.loads((out / "validation.json").read_text())
    assert report["schema"] == "deliversim.validation/1"
    inv = report["overall"]["inverse"]
    assert inv["tau_rel_err"] < 1e-6 and inv["root_residual"] < 1e-6  # mj_inverse agrees with the prediction
    assert summary["validation"]["file"] == "validation.json"
    assert summary["validation"]["passed"] == report["passed"]
    assert (out / "figures" / "validation_grf.png").read_bytes()[:8] == PNG_MAGIC


def test_unload_writes_the_run_folder(tmp_path, capsys):
    out = tmp_path / "unload"
    rc = main(["unload", "--out", str(out), "--quiet", "--weight", "40"])
    assert rc == 0
    u = UNLOAD_DEFAULTS
    _check_run_folder(out, "unload", [u["d1"], u["h1"]], [u["d2"], u["h2"]], 40.0)
    assert not (out / "validation.json").exists()
    assert "unload: Solve_Succeeded" in capsys.readouterr().out


BAD = {
    "negative weight": (["--weight", "-5"], "weight = -5 N is out of range; allowed: [0, 300] N"),
    "zero duration": (["--duration", "0"], "duration = 0 s is out of range; allowed: [0.3, 5] s"),
    "negative duration": (["--duration", "-0.5"], "duration = -0.5 s is out of range; allowed"),
    "below the floor": (["--h1", "-0.1"], "h1 = -0.1 m puts the box below the floor; allowed: [0, 1.8] m"),
    "out of reach": (["--d1", "0.8", "--h1", "0"], "box at d1 = 0.8 m, h1 = 0 m is out of reach"),
    "out of reach, end": (["--d2", "0", "--h2", "1.8"], "box at d2 = 0 m, h2 = 1.8 m is out of reach"),
    "unknown option": (["--bogus", "1"], "unrecognized arguments: --bogus 1; allowed: see"),
    "not a number": (["--weight", "heavy"], "invalid float value: 'heavy'; allowed: see 'deliversim {command} --help'"),
}


@pytest.mark.parametrize("command", ["lift", "unload"])
@pytest.mark.parametrize("case", list(BAD))
def test_bad_input_is_one_line_exit_2_and_writes_nothing(case, command, tmp_path, capsys):
    args, message = BAD[case]
    out = tmp_path / "run"
    with pytest.raises(SystemExit) as e:  # argparse errors exit; range errors return
        sys.exit(main([command, "--out", str(out), "--quiet", *args]))
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("deliversim: error: ")
    assert message.format(command=command) in err and "allowed" in err
    assert "Traceback" not in err
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_bad_input_leaves_an_existing_run_folder_untouched(tmp_path, capsys):
    out = tmp_path / "run"
    out.mkdir()
    (out / "keep.txt").write_text("mine")
    assert main(["lift", "--out", str(out), "--weight", "-1"]) == 2
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]
    assert [p.name for p in out.iterdir()] == ["keep.txt"] and (out / "keep.txt").read_text() == "mine"


def test_failed_solve_is_exit_1_with_status_and_writes_nothing(tmp_path, capsys):
    """A valid, reachable request IPOPT finds no feasible lift for: the heaviest allowed box
    (300 N) far ahead and low (0.9 m, 0.3 m). The hand reaches it, but held there its moment
    about the toes (~210 N m) would need the body's centre of mass behind the heels."""
    out = tmp_path / "run"
    rc = main(["lift", "--d1", "0.9", "--h1", "0.3", "--weight", "300", "--out", str(out), "--quiet"])
    err = capsys.readouterr().err
    assert rc == 1
    assert "lift solve failed: status " in err and "max constraint violation" in err and "nothing written" in err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_installed_command_reports_bad_input_without_traceback(tmp_path):
    """The real entry point in a fresh process: exit status 2, one line on stderr."""
    exe = Path(sys.executable).with_name("deliversim")
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    p = subprocess.run([str(exe), "lift", "--duration", "0", "--out", str(tmp_path / "r")], capture_output=True,
                       text=True, env=env, timeout=120)
    assert p.returncode == 2
    assert p.stderr == "deliversim: error: duration = 0 s is out of range; allowed: [0.3, 5] s\n"
    assert p.stdout == "" and not (tmp_path / "r").exists()

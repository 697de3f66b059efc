"""Bad input to `deliversim carry` / `deliversim deliver`: one line, exit 2, nothing written."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

EXE = str(Path(sys.executable).with_name("deliversim"))


@pytest.mark.parametrize(
    "argv, word",
    [
        (["carry", "--speed", "0"], "speed"),
        (["carry", "--speed", "-1"], "speed"),
        (["carry", "--speed", "3.5"], "speed"),  # beyond a running pace
        (["carry", "--step-length", "2.5"], "step length"),
        (["carry", "--step-length", "0.05"], "step length"),
        (["carry", "--speed", "0.4", "--step-length", "0.9"], "cadence"),
        (["deliver", "--steps", "0"], "steps"),
        (["deliver", "--steps", "-3"], "steps"),
        (["deliver", "--speed", "9"], "speed"),
        (["deliver", "--weight", "-10"], "weight"),
        (["deliver", "--h1", "-0.2"], "below the floor"),
        (["deliver", "--bogus"], "unrecognized"),
        (["carry", "--speed", "fast"], "invalid float"),
        (["carry", "--landing", "toe"], "invalid choice"),
        (["carry", "--landing", "heel", "--rocker-end", "0.25"], "rocker_end"),  # not on a knot
        (["carry", "--landing", "heel", "--rocker-end", "0.7"], "rocker_end"),  # at heel-off
        (["carry", "--model", "thesis", "--rocker-end", "0.3"], "needs landing"),
        (["deliver", "--landing", "toe"], "invalid choice"),
    ],
)
def test_bad_walking_input_is_refused(tmp_path, argv, word):
    out = tmp_path / "run"
    p = subprocess.run([EXE, *argv, "--out", str(out)], capture_output=True, text=True, timeout=120)
    assert p.returncode == 2, p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and word in lines[0], p.stderr
    assert "Traceback" not in p.stderr
    assert not out.exists()
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    "command, toml, word",
    [
        ("carry", "[carry]\nspeed = -1.0\n", "speed"),
        ("carry", "[carry]\nsped = 1.0\n", "sped"),
        ("carry", "[numerics]\nn_ctrl = 'many'\n", "n_ctrl"),
        ("carry", "[carry]\nlanding = 'toe'\n", "landing"),
        ("carry", "[numerics]\npassive_moments = 'yes'\n", "passive_moments"),
        ("carry", "[numerics]\nforce_velocity = 'yes'\n", "force_velocity"),
        ("deliver", "[deliver]\nlanding = 'toe'\n", "landing"),
        ("deliver", "[deliver]\nsteps = 0\n", "steps"),
        ("deliver", "[deliver]\nspeed = 'fast'\n", "speed"),
        ("deliver", "[lift]\nd1 = 0.5\n", "unknown table"),
        ("deliver", "not toml at all [", "TOML"),
    ],
)
def test_bad_walking_config_is_refused(tmp_path, command, toml, word):
    cfg = tmp_path / "c.toml"
    cfg.write_text(toml)
    out = tmp_path / "run"
    p = subprocess.run([EXE, command, "--config", str(cfg), "--out", str(out)], capture_output=True, text=True,
                       timeout=120)
    assert p.returncode == 2, p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and word in lines[0], p.stderr
    assert not out.exists()


def test_walking_config_resolves_with_options_winning(tmp_path):
    from deliversim.cli import build_parser
    from deliversim.config import resolve_run_config

    cfg = tmp_path / "c.toml"
    cfg.write_text("[deliver]\nspeed = 1.0\nsteps = 3\nweight = 120.0\n")
    args = build_parser().parse_args(["deliver", "--config", str(cfg), "--weight", "100"])
    rc = resolve_run_config(args)
    assert (rc.settings.speed, rc.settings.steps, rc.settings.weight) == (1.0, 3, 100.0)
    assert rc.as_dict()["deliver"]["steps"] == 3
    args = build_parser().parse_args(["carry", "--config", str(cfg.with_name("d.toml"))])
    with pytest.raises(Exception, match="no such file"):
        resolve_run_config(args)

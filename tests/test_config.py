"""--config files: precedence, errors (one line, exit 2, nothing written), the TOML writer,
and repeating a run exactly from its resolved_config.toml."""

from __future__ import annotations

import json
import tomllib
from dataclasses import fields

import pytest

from deliversim.cli import build_parser, main
from deliversim.config import dumps_toml, resolve_run_config
from deliversim.tasks.settings import Numerics


def write(path, text):
    path.write_text(text)
    return str(path)


def test_cli_option_given_wins_over_file_which_wins_over_default(tmp_path):
    cfg = write(tmp_path / "c.toml", "[lift]\nweight = 120\nduration = 1.5\nd1 = 0.45\n[numerics]\nmax_iter = 300\n"
                                     "[niosh]\ncoupling = 'fair'\nfrequency = 1\n")
    args = build_parser().parse_args(["lift", "--config", cfg, "--duration", "0.8", "--h1", "0.3"])
    c = resolve_run_config(args)
    s = c.settings
    assert (s.weight, s.duration, s.d1, s.h1, s.d2, s.h2) == (120.0, 0.8, 0.45, 0.3, 0.2, 1.0)
    assert s.numerics.max_iter == 300 and s.numerics.n_ctrl == 8
    assert (c.niosh.coupling, c.niosh.frequency, c.niosh.work_duration) == ("fair", 1.0, "short")
    # An option typed with its default value still wins over the file.
    args = build_parser().parse_args(["lift", "--config", cfg, "--weight", "80"])
    assert resolve_run_config(args).settings.weight == 80.0


def test_unload_reads_its_own_table_and_defaults(tmp_path):
    cfg = write(tmp_path / "u.toml", "[unload]\nweight = 60\n")
    c = resolve_run_config(build_parser().parse_args(["unload", "--config", cfg]))
    s = c.settings
    assert (s.d1, s.h1, s.d2, s.h2, s.weight) == (0.2, 1.0, 0.5, 0.3, 60.0)
    assert c.as_dict()["unload"]["weight"] == 60.0
    bad = write(tmp_path / "l.toml", "[lift]\nweight = 60\n")
    assert main(["unload", "--config", bad, "--out", str(tmp_path / "x")]) == 2


BAD = [
    ("[lift]\nwieght = 3\n", "[lift] unknown key 'wieght'; allowed: d1, h1, d2, h2, weight, duration"),
    ("[lift]\nweight = 'heavy'\n", "[lift] weight = 'heavy' must be a number (N)"),
    ("[lift]\nweight = true\n", "[lift] weight = True must be a number (N)"),
    ("[lift]\nweight = -4\n", "[lift] weight = -4 N is out of range; allowed: [0, 300] N"),
    ("[lift]\nduration = 9\n", "[lift] duration = 9 s is out of range; allowed: [0.3, 5] s"),
    ("[lift]\nh1 = -0.1\n", "[lift] h1 = -0.1 m puts the box below the floor"),
    ("[lft]\nweight = 3\n", "unknown table [lft]; allowed: [lift], [numerics], [niosh]"),
    ("lift = 3\n", "'lift' must be a table [lift], not a value"),
    ("[lift\nweight = 3\n", "not valid TOML"),
    ("[numerics]\nn_ctrl = 2\n", "[numerics] n_ctrl = 2 is out of range; allowed: [4, 60]"),
    ("[numerics]\nmax_iter = 2.5\n", "[numerics] max_iter = 2.5 must be an integer"),
    ("[numerics]\ntol = 0\n", "[numerics] tol = 0 is out of range"),
    ("[numerics]\nbalance_checks = -1\n", "[numerics] balance_checks = -1 is out of range; allowed: [0, 9]"),
    ("[numerics]\nmu_strategy = 'fast'\n", "[numerics] mu_strategy = 'fast' is not allowed; allowed: adaptive"),
    ("[niosh]\ncoupling = 'great'\n", "[niosh] coupling = 'great' is not allowed; allowed: good, fair, poor"),
    ("[niosh]\nfrequency = 40\n", "[niosh] frequency = 40 is out of range; allowed: [0, 15]"),
    ("[niosh]\nsignificant_control = 1\n", "[niosh] significant_control = 1 must be true or false"),
]


@pytest.mark.parametrize(("text", "message"), BAD)
def test_bad_config_is_one_line_exit_2_and_writes_nothing(tmp_path, capsys, text, message):
    cfg = write(tmp_path / "bad.toml", text)
    out = tmp_path / "run"
    assert main(["lift", "--config", cfg, "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"deliversim: error: {cfg}: ")
    assert message in err
    assert not out.exists()


def test_missing_config_file(tmp_path, capsys):
    assert main(["lift", "--config", str(tmp_path / "none.toml"), "--out", str(tmp_path / "r")]) == 2
    assert capsys.readouterr().err == f"deliversim: error: --config {tmp_path / 'none.toml'}: no such file\n"


def test_a_bad_value_typed_on_the_command_line_is_not_blamed_on_the_file(tmp_path, capsys):
    cfg = write(tmp_path / "c.toml", "[lift]\nweight = 100\n")
    assert main(["lift", "--config", cfg, "--duration", "9", "--out", str(tmp_path / "r")]) == 2
    assert capsys.readouterr().err == "deliversim: error: duration = 9 s is out of range; allowed: [0.3, 5] s\n"


def test_toml_writer_round_trips_exactly():
    tables = {"a": {"x": 0.1 + 0.2, "tiny": 1e-10, "big": 1.5e300, "n": 7, "neg": -3.25, "flag": False,
                    "s": 'say "hi"\\ok', "grid": [40.0, 80.0, 0.30000000000000004], "none": None}}
    back = tomllib.loads(dumps_toml(tables))
    expect = {"a": {k: v for k, v in tables["a"].items() if v is not None}}
    assert back == expect
    assert isinstance(back["a"]["n"], int) and isinstance(back["a"]["big"], float)


def test_resolved_config_repeats_the_run_exactly(tmp_path, capsys):
    cfg = write(tmp_path / "c.toml", "[lift]\nweight = 100\nd1 = 0.45\n[niosh]\ncoupling = 'poor'\n")
    r1, r2 = tmp_path / "r1", tmp_path / "r2"
    assert main(["lift", "--config", cfg, "--duration", "0.9", "--out", str(r1), "--quiet"]) == 0
    resolved = r1 / "resolved_config.toml"
    with open(resolved, "rb") as fh:
        data = tomllib.load(fh)
    summary = json.loads((r1 / "summary.json").read_text())
    assert data == summary["config"]  # the file and summary.json record the same inputs
    assert data["lift"] == {"d1": 0.45, "h1": 0.3, "d2": 0.2, "h2": 1.0, "weight": 100.0, "duration": 0.9}
    assert set(data["numerics"]) == {f.name for f in fields(Numerics)}  # every numerical input
    assert data["niosh"]["coupling"] == "poor"
    assert json.loads((r1 / "ergonomics.json").read_text())["niosh_task"]["coupling"] == "poor"
    assert main(["lift", "--config", str(resolved), "--out", str(r2), "--quiet"]) == 0
    assert (r1 / "trajectory.csv").read_bytes() == (r2 / "trajectory.csv").read_bytes()
    assert (r2 / "resolved_config.toml").read_text() == resolved.read_text()


def test_another_command_registers_its_settings(tmp_path):
    """A task whose settings have no numerics (as a walking command may): no [numerics] table."""
    import argparse
    from dataclasses import dataclass

    from deliversim.cli_errors import UsageError
    from deliversim.config import register_task_command

    @dataclass(frozen=True)
    class Walk:
        speed: float = 1.2
        steps: int = 2

        def validate(self):
            if not 0.3 < self.speed <= 2.0:
                raise UsageError(f"speed = {self.speed:g} m/s is out of range; allowed: (0.3, 2] m/s")
            return self

    register_task_command("walk_test", Walk, ("speed",))  # steps: a setting that is no option
    cfg = write(tmp_path / "w.toml", "[walk_test]\nspeed = 1.5\nsteps = 4\n")
    ns = argparse.Namespace(command="walk_test", config=cfg, speed=1.4, explicit={"speed"})
    c = resolve_run_config(ns)
    assert (c.settings.speed, c.settings.steps) == (1.4, 4)  # speed typed on the command line
    assert c.as_dict() == {"walk_test": {"speed": 1.4, "steps": 4}, "niosh": c.niosh.as_dict()}
    assert tomllib.loads(c.to_toml()) == c.as_dict()
    ns.config = write(tmp_path / "w2.toml", "[numerics]\nn_ctrl = 8\n")
    with pytest.raises(UsageError, match=r"unknown table \[numerics\]; allowed: \[walk_test\], \[niosh\]"):
        resolve_run_config(ns)
    ns.explicit = set()
    ns.config = write(tmp_path / "w3.toml", "[walk_test]\nspeed = 3.0\n")
    with pytest.raises(UsageError, match=r"w3.toml: \[walk_test\] speed = 3 m/s is out of range"):
        resolve_run_config(ns)

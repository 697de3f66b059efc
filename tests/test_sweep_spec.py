"""Grid specs of `deliversim sweep`: parsing, the cases they make, and bad specs (one line,
exit 2, nothing written). A worker's case runner on refused and broken cases (in process)."""

from __future__ import annotations

import pytest

from deliversim.cli import build_parser, main
from deliversim.sweep.spec import MAX_CASES, parse_values, resolve_sweep_spec
from deliversim.sweep.worker import run_case


def spec_of(*argv):
    return resolve_sweep_spec(build_parser().parse_args(["sweep", *argv]))


def test_value_lists_and_ranges():
    assert parse_values("40,80,120", "--weight") == (40.0, 80.0, 120.0)
    assert parse_values("0.6:1.2:4", "--duration") == (0.6, 0.8, 1.0, 1.2)
    assert parse_values("80", "--weight") == (80.0,)
    assert parse_values([40, 80.5], "[sweep] weight") == (40.0, 80.5)
    assert parse_values(0.5, "[sweep] d1") == (0.5,)


def test_cases_are_the_grid_product_in_task_order(tmp_path):
    cfg = tmp_path / "s.toml"
    cfg.write_text("[sweep]\nduration = [1.0, 0.6]\nweight = '40:120:3'\nworkers = 1\n[lift]\nd1 = 0.45\n"
                   "[numerics]\nmax_iter = 200\n")
    spec = spec_of("--config", str(cfg))
    assert list(spec.grid) == ["weight", "duration"]  # the task's order, not the file's
    assert spec.workers == 1
    cases = spec.cases()
    assert [(c["settings"]["weight"], c["settings"]["duration"]) for c in cases] == [
        (40.0, 1.0), (40.0, 0.6), (80.0, 1.0), (80.0, 0.6), (120.0, 1.0), (120.0, 0.6)]
    assert all(c["settings"]["d1"] == 0.45 and c["numerics"]["max_iter"] == 200 for c in cases)
    assert len({c["id"] for c in cases}) == 6
    assert [c["id"] for c in spec_of("--config", str(cfg)).cases()] == [c["id"] for c in cases]  # stable
    # An option on the command line replaces the file's grid for that parameter.
    spec2 = spec_of("--config", str(cfg), "--weight", "80", "--workers", "2")
    assert spec2.grid["weight"] == (80.0,) and spec2.workers == 2
    assert [c["id"] for c in spec2.cases()] == [cases[2]["id"], cases[3]["id"]]
    # Any change of an input (here a numerical one) is a different case.
    cfg.write_text("[sweep]\nduration = [1.0, 0.6]\nweight = '40:120:3'\n[lift]\nd1 = 0.45\n")
    assert spec_of("--config", str(cfg)).cases()[0]["id"] != cases[0]["id"]


def test_unload_sweep_uses_unload_geometry():
    spec = spec_of("--task", "unload", "--weight", "40,80")
    s = spec.cases()[0]["settings"]
    assert (s["d1"], s["h1"], s["d2"], s["h2"]) == (0.2, 1.0, 0.5, 0.3)
    assert spec.cases()[0]["task"] == "unload"


BAD = [
    (["--speed", "1.0,1.4"], "task 'lift' has no parameter 'speed' (walking speed applies to tasks that walk"),
    (["--task", "unload", "--speed", "1.0"], "task 'unload' has no parameter 'speed'"),
    (["--task", "dance"], "task 'dance' cannot be swept; allowed: lift, unload, carry, deliver"),
    (["--weight", "40,x"], "--weight '40,x': expected numbers like 40,80,120 or a range lo:hi:n"),
    (["--weight=-5,40"], "--weight: weight = -5 N is out of range; allowed: [0, 300] N"),
    (["--duration", "0.6:1.2:1"], "in lo:hi:n, n must be a whole number >= 2"),
    (["--duration", "0.1,1.0"], "--duration: duration = 0.1 s is out of range; allowed: [0.3, 5] s"),
    (["--h2", "2.5"], "--h2: h2 = 2.5 m is out of range"),
    (["--weight", "40,40"], "--weight: value 40 is given twice"),
    (["--weight", "nan"], "--weight: nan is not a finite number"),
    (["--workers", "0"], "workers = 0 is out of range; allowed: 1..256"),
    (["--weight", "0:300:101", "--duration", "0.3:5:101"], f"cases; allowed: at most {MAX_CASES}"),
]


@pytest.mark.parametrize(("argv", "message"), BAD)
def test_bad_grid_specs(tmp_path, capsys, argv, message):
    out = tmp_path / "sweep"
    assert main(["sweep", *argv, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("deliversim: error: ")
    assert message in err
    assert not out.exists()


BAD_FILES = [
    ("[sweep]\nweigth = [40]\n", "[sweep] unknown key 'weigth'; allowed: task, weight"),
    ("[sweep]\nweight = 'heavy'\n", "[sweep] weight 'heavy': expected numbers"),
    ("[sweep]\nweight = [40, true]\n", "[sweep] weight = True must be a number"),
    ("[sweep]\nweight = []\n", "[sweep] weight: no values"),
    ("[sweep]\ntask = 'unload'\n[lift]\nd1 = 0.3\n", "unknown table [lift]; allowed: [sweep], [unload]"),
    ("[sweep]\nworkers = 'two'\n", "[sweep] workers = 'two' must be an integer"),
    ("[lift]\nweight = 900\n", "[lift] weight = 900 N is out of range"),
    ("[numerics]\nn_samples = 1\n", "[numerics] n_samples = 1 is out of range"),
    ("sweep = 3\n", "'sweep' must be a table [sweep], not a value"),
    ("[sweep\n", "not valid TOML"),
]


@pytest.mark.parametrize(("text", "message"), BAD_FILES)
def test_bad_sweep_config_files(tmp_path, capsys, text, message):
    cfg = tmp_path / "bad.toml"
    cfg.write_text(text)
    out = tmp_path / "sweep"
    assert main(["sweep", "--config", str(cfg), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"deliversim: error: {cfg}")
    assert message in err
    assert not out.exists()


def test_case_runner_reports_refused_and_broken_cases_without_raising():
    good = spec_of("--weight", "80").cases()[0]
    refused = {**good, "settings": {**good["settings"], "weight": -5.0}}
    row = run_case(refused)
    assert row["status"] == "invalid" and "weight = -5 N is out of range" in row["error"]
    assert row["case_id"] == good["id"] and row["weight"] == -5.0 and row["build_time_s"] == 0.0
    far = {**good, "settings": {**good["settings"], "d1": 0.9, "h1": 0.0}}  # in range, out of reach
    row = run_case(far)
    assert row["status"] == "invalid" and "out of reach" in row["error"] and row["build_time_s"] == 0.0
    broken = {**good, "numerics": {**good["numerics"], "no_such_option": 1}}
    row = run_case(broken)
    assert row["status"] == "error" and row["error"].startswith("TypeError:")
    assert row["peak_spine_Nm"] != row["peak_spine_Nm"]  # NaN: no result is made up


def test_walking_tasks_sweep_speed_and_lift_refuses_it():
    from deliversim.cli_errors import UsageError
    from deliversim.sweep.tasks import check_params, get_task

    for name in ("carry", "deliver"):
        task = get_task(name)
        check_params(task, ["speed", "weight"])  # accepted
        assert task.defaults().speed == 1.2
    with pytest.raises(UsageError, match="walking speed applies to tasks that walk"):
        check_params(get_task("lift"), ["speed"])


def _sweep_args(argv):
    from deliversim.cli import build_parser

    return build_parser().parse_args(["sweep", *argv])


def test_population_gives_six_bodies_with_distinct_cases():
    from deliversim.sweep.spec import resolve_sweep_spec

    spec = resolve_sweep_spec(_sweep_args(["--population", "--weight", "40,80"]))
    cases = spec.cases()
    assert len(cases) == 12 and len({c["id"] for c in cases}) == 12
    bodies = {(c["body"]["sex"], c["body"]["stature"]) for c in cases}
    assert ("female", 1.525) in bodies and ("male", 1.87) in bodies and len(bodies) == 6
    assert spec.as_dict()["sweep"]["population"] is True


def test_body_grid_is_a_cartesian_product_over_the_base_body(tmp_path):
    from deliversim.sweep.spec import resolve_sweep_spec

    f = tmp_path / "s.toml"
    f.write_text('[sweep]\nsex = ["female", "male"]\n[body]\nbody_mass = 65.0\nscale_task = true\n')
    spec = resolve_sweep_spec(_sweep_args(["--config", str(f), "--stature", "1.6,1.8"]))
    got = [(c["body"]["sex"], c["body"]["stature"], c["body"]["body_mass"], c["body"]["scale_task"])
           for c in spec.cases()]
    assert got == [("female", 1.6, 65.0, True), ("female", 1.8, 65.0, True),
                   ("male", 1.6, 65.0, True), ("male", 1.8, 65.0, True)]


def test_no_body_grid_keeps_the_thesis_body_and_its_case_ids():
    from deliversim.sweep.spec import resolve_sweep_spec

    cases = resolve_sweep_spec(_sweep_args(["--weight", "40,80"])).cases()
    assert all("body" not in c for c in cases)  # the ids of earlier sweeps still match


def test_a_delivery_sweep_takes_the_walking_numerics(tmp_path):
    """DeliverySettings.numerics are the walking phases' (the lift and unload set their
    own): the spec's cases carry them, and a [numerics] table sets them, ranges checked."""
    from deliversim.cli_errors import UsageError
    from deliversim.sweep.spec import resolve_sweep_spec
    from deliversim.tasks.carry import human_numerics
    from deliversim.tasks.settings import Numerics

    spec = resolve_sweep_spec(_sweep_args(["--task", "deliver", "--speed", "1.0,1.2"]))
    assert [c["settings"]["speed"] for c in spec.cases()] == [1.0, 1.2]
    assert all(Numerics(**c["numerics"]) == human_numerics() for c in spec.cases())  # the default model's
    f = tmp_path / "s.toml"
    f.write_text('[sweep]\ntask = "deliver"\n[numerics]\nankle_tendon = 600.0\n')
    spec = resolve_sweep_spec(_sweep_args(["--config", str(f)]))
    assert all(c["numerics"]["ankle_tendon"] == 600.0 for c in spec.cases())
    assert spec.as_dict()["numerics"]["ankle_tendon"] == 600.0
    f.write_text('[sweep]\ntask = "deliver"\n[numerics]\nankle_tendon = -1.0\n')
    with pytest.raises(UsageError, match="ankle_tendon"):
        resolve_sweep_spec(_sweep_args(["--config", str(f)]))

"""The delivery's walking model (DeliverySettings.rocker_end, toe_roll, pelvis_tilt and the
walking phases' numerics, [numerics] of `deliversim deliver`): the transitions take the
step's objective terms and model options on their own grid, and with join = 'mid_stance'
their push-offs roll off the toes' tip as the step's do (issue 15, item 4)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from deliversim import cli
from deliversim.cli_errors import UsageError
from deliversim.tasks.carry import carry_numerics
from deliversim.tasks.deliver import DeliverySettings, transition_of
from deliversim.tasks.transition import (
    START_MID_INTERVALS,
    START_MID_LEFT,
    START_MID_RIGHT,
    STOP_MID_INTERVALS,
    STOP_MID_LEFT,
    STOP_MID_RIGHT,
    first_swing,
    rolled,
    transition_numerics,
    transition_problem,
)

HUMAN_NUMERICS = replace(carry_numerics(), force_rate=1e-4, torque_rate=1e-4, passive_moments=True,
                         joint_acceleration=0.01, ankle_tendon=600.0)


def test_every_push_off_ends_on_the_toes_tip_and_nothing_else_moves():
    """rolled(): each pivot on the ball followed by a swing gives its last knot interval to
    the tip (0.1 of a step: one of the step's ten); the schedules still tile their phase."""
    for leg, n in ((START_MID_LEFT, START_MID_INTERVALS), (START_MID_RIGHT, START_MID_INTERVALS),
                   (STOP_MID_LEFT, STOP_MID_INTERVALS), (STOP_MID_RIGHT, STOP_MID_INTERVALS)):
        assert rolled(leg, 0.0) == list(leg)
        r = rolled(leg, 0.1)
        assert r[0][0] == 0 and r[-1][1] == n and all(a[1] == b[0] for a, b in zip(r, r[1:], strict=False))
        for k, (a, b, mode) in enumerate(r):
            if mode == "tip":
                assert b - a == 1 and r[k - 1][2] == "pivot" and r[k + 1][2] == "swing"
        pushes = sum(1 for k, e in enumerate(leg[:-1]) if e[2] == "pivot" and leg[k + 1][2] == "swing")
        assert sum(1 for e in r if e[2] == "tip") == pushes
        assert [e for e in r if e[2] not in ("pivot", "tip")] == [e for e in leg if e[2] != "pivot"]
        first, then = first_swing(r)
        assert first + then == r and then[0][2] == "swing" and all(e[2] != "swing" for e in first)
    with pytest.raises(ValueError, match="leaves no pivot"):
        rolled([(0, 1, "pivot"), (1, 5, "swing")], 0.1)


def test_the_transitions_take_the_walking_numerics_on_their_own_grid():
    """The model options and objective terms come from the delivery's [numerics]; the grid
    and the rates stay the transition's (the default walking numerics give the transitions
    of before)."""
    for kind in ("start_mid", "stop_mid", "start", "stop"):
        assert transition_numerics(kind, carry_numerics()) == transition_numerics(kind)
        num = transition_numerics(kind, replace(HUMAN_NUMERICS, n_ctrl=17, n_samples=61))
        base = transition_numerics(kind)
        assert (num.n_ctrl, num.n_samples) == (base.n_ctrl, base.n_samples)
        assert num.passive_moments and num.ankle_tendon == 600.0
        assert (num.force_rate, num.torque_rate) == (base.force_rate, base.torque_rate)  # the transitions' own
        assert num.joint_acceleration == 0.01 and num.max_iter == base.max_iter


def test_the_mid_stance_transitions_roll_off_the_toes(skeleton):
    """With toe_roll the start's three push-offs and the stop's one hold the tip where it
    lay (the tip constraints at the samples and check points), only the toe loaded there."""
    s = DeliverySettings(landing="heel", join="mid_stance", rocker_end=0.3, toe_roll=0.1, pelvis_tilt=5.0,
                         numerics=HUMAN_NUMERICS).validate(skeleton)
    assert s.carry().toe_roll == 0.1 and s.carry().numerics is HUMAN_NUMERICS
    for kind, sides in (("start_mid", {"l", "r"}), ("stop_mid", {"r"})):
        pb = transition_of(skeleton, s, kind)
        names = set(pb.g_names)
        assert {f"tip_{side}_y" for side in sides} <= names and {f"tip_{side}_z" for side in sides} <= names
        plain = transition_problem(skeleton, transition_numerics(kind), kind)
        assert not any(g.startswith("tip_") for g in plain.g_names)
        assert pb.structure_key != plain.structure_key  # its seeds are its own
    with pytest.raises(ValueError, match="mid-stance transitions only"):
        transition_problem(skeleton, transition_numerics("stop"), "stop", 0.1)


def test_a_toe_roll_needs_the_mid_stance_join(tmp_path, capsys):
    """The heel-strike transitions push off on the ball: a clear one-line error, exit 2,
    nothing written, from the option and from the TOML key."""
    with pytest.raises(UsageError, match="toe_roll in a delivery needs join = 'mid_stance'"):
        DeliverySettings(landing="heel", toe_roll=0.1).validate()
    out = tmp_path / "run"
    assert cli.main(["deliver", "--landing", "heel", "--toe-roll", "0.1", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "needs join = 'mid_stance'" in err[0]
    f = tmp_path / "task.toml"
    f.write_text('[deliver]\nlanding = "heel"\njoin = "mid_stance"\ntoe_roll = 0.15\n')
    assert cli.main(["deliver", "--config", str(f), "--out", str(out)]) == 2
    assert "toe_roll = 0.15 must be a multiple of 1/10" in capsys.readouterr().err
    assert not out.exists()


def test_deliver_reads_the_walking_numerics_from_its_config(tmp_path):
    """[numerics] of a deliver config sets the walking phases' numerics (ranges checked as
    for carry); the options of the foot (rocker, roll, pelvis bound) are [deliver] keys."""
    from deliversim.config import resolve_run_config

    f = tmp_path / "task.toml"
    f.write_text('[deliver]\nlanding = "heel"\njoin = "mid_stance"\nrocker_end = 0.3\ntoe_roll = 0.1\n'
                 'pelvis_tilt = 5.0\n[numerics]\npassive_moments = true\nankle_tendon = 600.0\n')
    parser = cli.build_parser()
    cfg = resolve_run_config(parser.parse_args(["deliver", "--config", str(f), "--pelvis-tilt", "8"]))
    s = cfg.settings
    assert (s.rocker_end, s.toe_roll, s.pelvis_tilt) == (0.3, 0.1, 8.0)  # the option wins over the file
    assert s.numerics.passive_moments and s.numerics.ankle_tendon == 600.0
    assert s.numerics.n_samples == carry_numerics().n_samples  # the rest the walking defaults
    assert cfg.as_dict()["numerics"]["ankle_tendon"] == 600.0
    assert np.isclose(s.carry().pelvis_tilt, 8.0)


def test_a_walking_model_sets_the_defaults_and_every_field_given_wins(tmp_path):
    """DeliverySettings.for_model / CarrySettings.for_model, --model and the `model` key:
    the model's fields, any field given over them, the option over the file; a bad model
    is a one-line usage error."""
    from deliversim.config import resolve_run_config
    from deliversim.tasks.carry import CarrySettings
    from deliversim.tasks.walking_model import human_numerics

    h = DeliverySettings.for_model("human")
    assert (h.landing, h.join, h.rocker_end, h.toe_roll, h.pelvis_tilt) == ("heel", "mid_stance", 0.3, 0.1, 5.0)
    assert h.numerics == human_numerics() and h.numerics.passive_moments and h.numerics.ankle_tendon == 600.0
    assert DeliverySettings.for_model("thesis") == DeliverySettings()
    assert CarrySettings.for_model("thesis") == CarrySettings()
    c = CarrySettings.for_model("human", speed=1.4, pelvis_tilt=8.0)
    assert (c.speed, c.pelvis_tilt, c.toe_roll, c.join) == (1.4, 8.0, 0.1, "mid_stance")
    parser = cli.build_parser()
    f = tmp_path / "task.toml"
    f.write_text('[deliver]\nmodel = "human"\ntoe_roll = 0.0\n[numerics]\nankle_tendon = 400.0\n')
    cfg = resolve_run_config(parser.parse_args(["deliver", "--config", str(f), "--pelvis-tilt", "8"]))
    s = cfg.settings
    assert (s.landing, s.join, s.rocker_end, s.toe_roll, s.pelvis_tilt) == ("heel", "mid_stance", 0.3, 0.0, 8.0)
    assert s.numerics.passive_moments and s.numerics.ankle_tendon == 400.0  # over the model's numerics
    assert cfg.as_dict()["deliver"]["model"] == "human"
    cfg = resolve_run_config(parser.parse_args(["deliver", "--config", str(f), "--model", "thesis"]))
    assert (cfg.settings.landing, cfg.settings.toe_roll) == ("flat", 0.0) and not cfg.settings.numerics.passive_moments
    f.write_text('[carry]\nmodel = "person"\n')
    with pytest.raises(UsageError, match=r"\[carry\] model = 'person' is not one of thesis, human"):
        resolve_run_config(parser.parse_args(["carry", "--config", str(f)]))
    f.write_text('[lift]\nmodel = "human"\n')
    with pytest.raises(UsageError, match="unknown key 'model'"):
        resolve_run_config(parser.parse_args(["lift", "--config", str(f)]))

"""The carrying gait cycle against the normal-walking band (deliversim.viz.gait_cycle)."""

from __future__ import annotations

import numpy as np
import pytest

from deliversim.tasks.carry import CarrySettings, solve_carry
from deliversim.tasks.dense import dense_sequence
from deliversim.viz.gait_cycle import PANELS, gait_cycle_figure, normal_walking, stride


def test_the_reference_band_has_the_published_features():
    """Schwartz et al. 2008, free speed: two GRF humps and a trough, knee flexion in loading
    and in swing, foot off near 60 % (the features the figure is read for)."""
    ref = normal_walking()
    pct = ref["cycle_percent"]
    assert pct[0] == 0.0 and pct[-1] == 100.0 and len(pct) == 51
    for key, _, _ in PANELS:
        assert np.all(ref[f"{key}_sd"] >= 0.0) and np.all(np.isfinite(ref[f"{key}_mean"]))
    knee, grf = ref["knee_flexion_mean"], ref["vgrf_mean"]
    loading, swing = pct <= 30, (pct >= 60) & (pct <= 90)
    assert 15.0 <= knee[loading].max() <= 22.0 and 55.0 <= knee[swing].max() <= 65.0
    first, second = grf[pct <= 25].max(), grf[(pct >= 35) & (pct <= 55)].max()
    trough = grf[(pct > 20) & (pct < 40)].min()
    assert 1.0 <= first <= 1.25 and 1.0 <= second <= 1.25 and trough < min(first, second) - 0.2
    assert np.all(grf[pct >= 64] == 0.0)


@pytest.fixture(scope="module")
def step(skeleton):
    return solve_carry(skeleton, CarrySettings.for_model("thesis"))


@pytest.mark.parametrize("steps", [1, 3])
def test_the_stride_is_continuous_where_the_legs_swap(step, steps):
    """The cycle's second half is the other leg over the same step: by the step's mirror
    symmetry it continues the first half at 50 % (angles and the foot's force)."""
    L = step.extra["step_length_m"]
    motion = dense_sequence([(step, k * L, k % 2 == 1, "carry") for k in range(steps)])
    s = stride(motion, step.result.duration)
    assert s["side"] == "r"
    mid = np.flatnonzero(s["cycle_percent"] == 50.0)[0]
    for key, _, unit in PANELS:
        jump = abs(s[key][mid + 1] - s[key][mid]) - abs(s[key][mid + 2] - s[key][mid + 1])
        assert abs(jump) < (0.3 if unit == "deg" else 0.02), key
    weight_share = s["vgrf"]
    assert weight_share[0] < 0.02 and weight_share[-1] < 0.02  # lands unloaded, swings unloaded
    assert weight_share[s["cycle_percent"] <= 40].max() > 1.0  # carries the body in stance
    assert np.all(weight_share[(s["cycle_percent"] > 62) & (s["cycle_percent"] < 98)] == 0.0)  # swing


def test_the_figure_draws_band_and_prediction(step, tmp_path):
    motion = dense_sequence([(step, 0.0, False, "carry")])
    fig = gait_cycle_figure(motion, step.result.duration)
    assert len(fig.axes) == 4
    for ax in fig.axes:
        assert len(ax.collections) == 1 and len(ax.lines) == 2  # the band, its mean, the prediction
    path = tmp_path / "gait_cycle.png"
    fig.savefig(path, dpi=80)
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_the_stride_starts_at_heel_strike_when_rows_miss_it(step):
    """A delivery's rows lie on its 200 Hz grid, not on the phase start: the cycle still
    starts where the landing foot touches down (its force 0), as on an aligned grid."""
    from deliversim.tasks.dense import evaluate_phase

    T = step.result.duration
    aligned = stride(evaluate_phase(step, np.linspace(0.0, T, 901)), T)
    shifted = stride(evaluate_phase(step, np.arange(0.0025, T, 0.005)), T)
    assert shifted["vgrf"][0] < 0.005 and aligned["vgrf"][0] < 1e-9
    inner = (np.abs(shifted["cycle_percent"] - 50.0) > 2.0) & (shifted["cycle_percent"] > 2.0)
    inner &= shifted["cycle_percent"] < 98.0
    # The forces are linear between the optimisation's samples: a 5 ms grid cuts their kinks
    # there by up to 2.5 ms, so they may differ by the steepest slope times that.
    slope = np.abs(np.diff(aligned["vgrf"])).max() / (T / (len(aligned["vgrf"]) // 2))
    for key, _, unit in PANELS:
        tol = 0.5 if unit == "deg" else 0.0025 * slope
        np.testing.assert_allclose(shifted[key][inner], aligned[key][inner], atol=tol, err_msg=key)


def test_a_step_joined_at_mid_stance_starts_its_cycle_at_the_landing_inside_it(skeleton, step):
    """A mid-stance step (tasks.carry_midstance) lands its left foot half-way through: the
    cycle starts there, the left leg's, and is the same gait as the heel-strike step's
    played from its landing (two steps of each, 1 kHz)."""
    from deliversim.tasks.carry_midstance import solve_mid_stance

    settings = CarrySettings.for_model("thesis", landing="heel", join="mid_stance")
    mid = solve_mid_stance(skeleton, settings)
    L, T = mid.extra["step_length_m"], mid.result.duration
    motion = dense_sequence([(mid, k * L, k % 2 == 1, "carry") for k in range(2)], rate=1000.0)
    s = stride(motion, T)
    assert s["side"] == "l"
    assert s["vgrf"][0] < 0.01 and s["vgrf"][s["cycle_percent"] <= 40].max() > 1.0
    assert np.all(s["vgrf"][(s["cycle_percent"] > 62) & (s["cycle_percent"] < 98)] == 0.0)
    heel = solve_carry(skeleton, CarrySettings.for_model("thesis", landing="heel"))
    ref = stride(dense_sequence([(heel, k * L, k % 2 == 1, "carry") for k in range(2)], rate=1000.0), T)
    # the same landing, rolling and push-off: the knee within a few degrees (the two steps
    # differ by their joins' rows only: docs/findings/smooth_walking.md, "Joins at mid-stance")
    assert np.abs(s["knee_flexion"] - ref["knee_flexion"]).max() < 12.0
    assert stride(dense_sequence([(mid, 0.0, False, "carry")], rate=1000.0), T) is None  # half a step after it

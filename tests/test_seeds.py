"""Warm-start seeds: they fit the current problems, they are converged points of them, and
they change where IPOPT starts, not the answer."""

from __future__ import annotations

import numpy as np
import pytest

from deliversim.tasks import seeds
from deliversim.tasks.carry import CarrySettings, carry_problem, solve_carry
from deliversim.tasks.lift import lift_problem, solve_lift
from deliversim.tasks.seed_kinds import seed_problems
from deliversim.tasks.settings import LiftSettings, Numerics

KINDS = ("lift", "lift_still", "lift_from_state", "lift_from_still", "carry", "carry_mid", "transition_start",
         "transition_stop", "transition_start_heel", "transition_stop_flat", "transition_start_mid",
         "transition_stop_mid", "carry_mid_human", "transition_start_mid_human", "transition_start_mid3_human",
         "transition_stop_mid_human")
assert set(KINDS) == set(seed_problems(None))  # every kind of seed is checked


def _problem(skel, kind):
    return seed_problems(skel)[kind]()


# Every seed's structure is checked; every RESOLVE_EVERY-th one (and its default case) is
# re-solved in the fast suite (the start's 24 took 115 s), all of them in the slow one.
RESOLVE_EVERY = 4


@pytest.mark.parametrize("kind", KINDS)
def test_shipped_seeds_fit_and_are_converged_points(skeleton, kind):
    """Stale seeds (a problem changed its structure or its objective) fail here: rerun
    scripts/make_seeds.py."""
    _check_seeds(skeleton, kind, RESOLVE_EVERY)


@pytest.mark.slow
@pytest.mark.parametrize("kind", KINDS)
def test_every_shipped_seed_is_a_converged_point(skeleton, kind):
    _check_seeds(skeleton, kind, 1)


def _check_seeds(skeleton, kind: str, every: int) -> None:
    pb = _problem(skeleton, kind)
    lib = seeds.library(kind)
    assert lib, f"no seeds for {kind}"
    for s in lib:
        assert s.key == pb.structure_key, f"{s.name} is stale: rerun scripts/make_seeds.py"
    default = ("__80N_1.2", "__baseline", "__80N")
    for s in [s for k, s in enumerate(lib) if k % every == 0 or s.name.endswith(default)]:
        r = pb.solve(pb.unpack_params(s.params), s.x, lam=(s.lam_x, s.lam_g), seeded=True)  # as a run starts from it
        assert r.success, (s.name, r.status)
        assert r.status == "Solve_Succeeded" and r.iterations <= 10, (s.name, r.status, r.iterations)
        # Same point: the joint profiles (control points) and the objective (force splits
        # and bound-active toe pitches have nearly flat directions: ~1e-4 moves).
        C = pb.layout.unpack(r.x)["C"]
        np.testing.assert_allclose(C, pb.layout.unpack(s.x)["C"], atol=1e-3)  # rad, m
        f_seed = float(pb.solver.get_function("nlp_f")(s.x, s.params))
        assert r.objective == pytest.approx(f_seed, rel=1e-5)  # IPOPT tol 1e-8 (scaled), not exact


def test_seeded_and_cold_lift_agree(skeleton, monkeypatch):
    """100 N from the 80 N baseline's seed (the 100 N seed hidden) and from the guess."""
    shipped = seeds.library
    monkeypatch.setattr(seeds, "library", lambda phase: [s for s in shipped(phase) if s.name == "lift__baseline"])
    seeded = solve_lift(skeleton, LiftSettings(weight=100.0))
    assert seeded.result.start == "seed lift__baseline"
    monkeypatch.setenv(seeds.ENV_SWITCH, "0")
    cold = solve_lift(skeleton, LiftSettings(weight=100.0))
    assert cold.result.start == "guess"
    assert seeded.result.iterations < cold.result.iterations
    assert seeded.result.objective == pytest.approx(cold.result.objective, rel=1e-6)
    np.testing.assert_allclose(seeded.motion.q, cold.motion.q, atol=1e-4)


def test_seeded_and_cold_carry_agree(skeleton, monkeypatch):
    """The baseline step from the automatic guess (hundreds of iterations) and from a
    neighbouring seed (a few dozen) is the same optimum (objective 0.1357; the baseline's
    own stored seed sits in another, at 0.1491: docs/findings/carrying.md)."""
    seeded = solve_carry(skeleton, CarrySettings.for_model("thesis"), exclude_seeds=("carry__80N_1.2",))
    assert seeded.result.start.startswith(("seed carry__", "blend of seeds")) and "80N_1.2" not in seeded.result.start
    monkeypatch.setenv(seeds.ENV_SWITCH, "0")
    cold = solve_carry(skeleton, CarrySettings.for_model("thesis"))
    assert cold.result.start.startswith("guess (first solved with the stance knee capped at ")  # the best of the caps
    assert seeded.result.objective == pytest.approx(cold.result.objective, rel=1e-6)
    np.testing.assert_allclose(seeded.motion.q, cold.motion.q, atol=1e-3)


def test_between_seeds_the_start_is_a_convex_blend_that_reaches_the_same_optimum(skeleton, monkeypatch):
    """80 N at 1.15 m/s lies between stored steps: the blend's parameters are a convex
    combination of its seeds' and nearer to the requested ones than the nearest seed's; the
    solve from it ends at least as low as the solve from the nearest seed alone."""
    settings = CarrySettings.for_model("thesis", speed=1.15)
    pb = carry_problem(skeleton, settings.numerics)
    blended = solve_carry(skeleton, settings)
    params = blended.params
    mixed = seeds.blend("carry", pb, params)
    assert mixed is not None and blended.result.start == f"blend of seeds {mixed.name}"
    parts = [
        (float(w), seeds._load(seeds.SEED_DIR / f"{n}.npz")) for w, n in (t.split(" ") for t in mixed.name.split(" + "))
    ]
    weights = np.array([w for w, _ in parts])
    assert len(parts) >= 2 and np.all(weights > 0) and weights.sum() == pytest.approx(1.0, abs=0.02)
    np.testing.assert_allclose(mixed.params, sum(w * s.params for w, s in parts), rtol=0.02, atol=1e-3)
    p, sc = pb.pack_params(params), seeds._scales(pb)
    nearest = seeds.nearest("carry", pb, params)
    assert np.linalg.norm((mixed.params - p) / sc) < np.linalg.norm((nearest.params - p) / sc)
    monkeypatch.setattr(seeds, "blend", lambda *a, **k: None)
    plain = solve_carry(skeleton, settings)
    assert plain.result.start == f"seed {nearest.name}"
    # The step has several optima close together (docs/findings/seeds.md): the blend's start
    # ends in one at least as low as the nearest seed's; restarted without its multipliers,
    # the nearest seed's solve falls into the blend's. "As low" to IPOPT's tol (1e-8): since
    # the starts from seeds stop at 5e-10 feasibility (problem.SEEDED_OPTIONS) the two solves
    # of one optimum end 5e-9 apart.
    assert blended.result.objective <= plain.result.objective * (1 + 1e-8)
    assert blended.result.objective == pytest.approx(plain.result.objective, rel=1e-4)
    again = pb.solve(plain.params, plain.result.x)
    # The same optimum: neighbouring ones lie ~1e-5 apart in objective (docs/findings/seeds.md),
    # two solves of one optimum from different starts agree to IPOPT's tolerance (~5e-8).
    assert again.success and again.objective == pytest.approx(blended.result.objective, rel=1e-6)
    np.testing.assert_allclose(pb.layout.unpack(again.x)["C"], pb.layout.unpack(blended.result.x)["C"], atol=1e-3)


def test_at_a_seed_the_blend_is_that_seed(skeleton):
    pb = carry_problem(skeleton, CarrySettings.for_model("thesis").numerics)
    own = seeds.nearest("carry", pb, solve_carry(skeleton, CarrySettings.for_model("thesis")).params)
    assert seeds.blend("carry", pb, pb.unpack_params(own.params)) is None


def test_a_failing_seed_falls_back_to_the_next_seeds_then_the_guess(skeleton, tmp_path, monkeypatch):
    """seeds.NEXT_SEEDS: where the nearest seed fails, the next nearest stored one (here the
    second of the lift's candidates) starts the solve; with no other seed, the guess."""
    pb = lift_problem(skeleton, Numerics(), False)
    good = seeds.library("lift")[0]
    bad = seeds.Seed("lift__bad", good.key, good.params, np.full_like(good.x, np.nan), good.lam_x, good.lam_g)
    params = pb.unpack_params(good.params)
    second = seeds._candidates("lift", pb, params, ())[1]
    monkeypatch.setattr(seeds, "nearest", lambda *a, **k: bad)
    r = seeds.solve_from_seed_or_guess("lift", pb, params, lambda: good.x)
    assert r.success and r.start == f"seed {second.name} (the nearest failed)", r.start
    monkeypatch.setattr(seeds, "_candidates", lambda *a, **k: [bad])
    r = seeds.solve_from_seed_or_guess("lift", pb, params, lambda: good.x)
    assert r.success
    assert r.start == "guess (the seed failed)"
    assert r.iterations > 0


def test_switch_off_and_structure_mismatch_give_no_seed(skeleton, monkeypatch):
    pb = lift_problem(skeleton, Numerics(), False)
    params = pb.unpack_params(seeds.library("lift")[0].params)
    assert seeds.nearest("lift", pb, params) is not None
    assert seeds.nearest("carry", pb, params) is None  # other structure
    monkeypatch.setenv(seeds.ENV_SWITCH, "0")
    assert seeds.nearest("lift", pb, params) is None


def test_refuses_to_store_a_failed_solve(skeleton, tmp_path):
    pb = lift_problem(skeleton, Numerics(), False)
    s = seeds.library("lift")[0]
    r = pb.solve(pb.unpack_params(s.params), s.x, lam=(s.lam_x, s.lam_g))
    from dataclasses import replace

    with pytest.raises(ValueError, match="failed"):
        seeds.save("lift", "x", pb, pb.unpack_params(s.params), replace(r, success=False), tmp_path)
    assert not list(tmp_path.iterdir())


def test_without_a_seed_of_its_structure_a_solve_starts_near_one_of_another(skeleton):
    """seeds.other_structure: the human step with a shorter toe roll (another schedule, the
    same variables) has no seed of its own; it starts from the stored human step's x (primal
    only, as near an optimum) instead of the automatic guess, and converges there."""
    from deliversim.tasks.carry import step_params
    from deliversim.tasks.carry_midstance import mid_stance_problem
    from deliversim.tasks.deliver import DeliverySettings

    c = DeliverySettings.for_model("human").carry()
    pb = mid_stance_problem(skeleton, c.numerics, c.rocker_end, 0.1, float(np.radians(c.pelvis_tilt)))
    params = step_params(c, c.weight / skeleton.gravity)
    kind = "carry_mid_human"
    assert seeds.nearest(kind, pb, params) is None
    other = seeds.other_structure(kind, pb, params)
    assert other is not None and other.key != pb.structure_key and other.name == f"{kind}__80N_1.2"

    def no_guess():
        raise AssertionError("the automatic guess was used")

    r = seeds.solve_from_seed_or_guess(kind, pb, params, no_guess)
    assert r.success and r.max_violation <= 1e-6
    assert r.start == f"seed {kind}__80N_1.2 of another structure (primal only)", r.start

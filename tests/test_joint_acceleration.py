"""The joint-acceleration term of the objective (Numerics.joint_acceleration): it is the
integral it claims to be, and it does what it is for (slower, smoother joints)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from deliversim.model.skeleton import ACTUATED_DOFS
from deliversim.tasks import seeds
from deliversim.tasks.lift import lift_problem
from deliversim.tasks.problem import JOINT_ACCELERATION_SCALE
from deliversim.tasks.settings import Numerics

WEIGHT = 0.5  # large enough to move the baseline lift's optimum


def _trapezoid_of_squared_accelerations(pb, x, p) -> float:
    """int sum_j (qdd_j / scale)^2 dt over the actuated joints, in numpy from the solution's
    samples (trapezoid rule on the phase's uniform grid)."""
    _, _, qdd, _, _, T, _ = (np.asarray(v) for v in pb.out_fn(x, p))
    integrand = np.sum((qdd[:, list(ACTUATED_DOFS)] / JOINT_ACCELERATION_SCALE) ** 2, axis=1)
    S = len(integrand)
    w = np.full(S, 1.0 / (S - 1))
    w[[0, -1]] *= 0.5
    return float(T.item()) * float(w @ integrand)


@pytest.fixture(scope="module")
def problems(skeleton):
    plain = lift_problem(skeleton, Numerics(), False)
    with_acc = lift_problem(skeleton, replace(Numerics(), joint_acceleration=WEIGHT), False)
    seed = next(s for s in seeds.library("lift") if s.name == "lift__baseline")
    return plain, with_acc, seed


def test_the_term_is_the_weighted_integral_of_the_squared_accelerations(problems):
    plain, with_acc, seed = problems
    assert with_acc.structure_key == plain.structure_key  # the same constraints: the seeds fit
    f0 = float(plain.solver.get_function("nlp_f")(seed.x, seed.params))
    f1 = float(with_acc.solver.get_function("nlp_f")(seed.x, seed.params))
    expected = WEIGHT * _trapezoid_of_squared_accelerations(plain, seed.x, seed.params)
    assert expected > 1e-3 * f0  # not a vanishing term
    assert f1 - f0 == pytest.approx(expected, rel=1e-9)


def test_it_makes_the_lift_smoother(problems):
    plain, with_acc, seed = problems
    params = plain.unpack_params(seed.params)
    r0 = plain.solve(params, seed.x, lam=(seed.lam_x, seed.lam_g), seeded=True)
    r1 = with_acc.solve(params, seed.x, lam=(seed.lam_x, seed.lam_g), seeded=True)
    assert r0.success and r1.success
    a0 = _trapezoid_of_squared_accelerations(plain, r0.x, seed.params)
    a1 = _trapezoid_of_squared_accelerations(plain, r1.x, seed.params)
    assert a1 < 0.9 * a0  # the accelerations it prices come down

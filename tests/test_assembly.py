"""The NLP derivatives assembled from per-sample functions (deliversim.tasks.assembly)
against CasADi's own derivatives of the composed graph: the same NLP."""

from __future__ import annotations

from dataclasses import replace

import casadi as ca
import numpy as np
import pytest

from deliversim.tasks.carry import carry_numerics, carry_problem
from deliversim.tasks.lift import lift_problem
from deliversim.tasks.settings import Numerics


def _direct(pb):
    """nlpsol's own derivative Functions of the composed SX graph."""
    a = pb.assembled
    x, _, p = a.symbols
    f, g = a.composed(list(a.expressions))
    solver = ca.nlpsol("direct", "ipopt", {"x": x, "p": p, "f": f, "g": g}, {"print_time": False})
    return {k: solver.get_function(k) for k in ("nlp_grad_f", "nlp_jac_g", "nlp_hess_l")}


def _point(pb, rng):
    """A point inside the bounds near the middle, parameters that make sense."""
    lo, hi = np.where(np.isfinite(pb.lbx), pb.lbx, -1.0), np.where(np.isfinite(pb.ubx), pb.ubx, 1.0)
    x = lo + (hi - lo) * rng.uniform(0.3, 0.7, size=lo.shape)
    p = rng.uniform(0.5, 1.5, size=sum(pb.param_sizes.values()))
    return x, p


@pytest.mark.parametrize("which", ["lift", "carry"])
def test_assembled_derivatives_equal_casadis_of_the_composed_graph(skeleton, which):
    """f, g, grad f, jac g and the Lagrangian's Hessian (triangle) at a random point with
    random multipliers, to 1e-9 of their size; the lift has a fixed duration, the carrying
    step a free one (in every sample's inputs) and check points through the leg map."""
    if which == "lift":
        pb = lift_problem(skeleton, Numerics(n_ctrl=6, n_samples=9), False)
    else:
        pb = carry_problem(skeleton, replace(carry_numerics(), n_samples=11, checks_per_interval=1))
    rng = np.random.default_rng(3)
    x, p = _point(pb, rng)
    lam = rng.normal(size=len(pb.lbg))
    direct = _direct(pb)
    mine = pb.assembled.derivatives
    for key, name in (("grad_f", "nlp_grad_f"), ("jac_g", "nlp_jac_g")):
        for a, b in zip(mine[key](x, p), direct[name](x, p), strict=True):
            a, b = ca.densify(a).full(), ca.densify(b).full()
            assert np.max(np.abs(a - b)) <= 1e-9 * max(1.0, np.max(np.abs(b))), (key, np.max(np.abs(a - b)))
    a = ca.densify(mine["hess_lag"](x, p, 0.7, lam)).full()
    b = ca.densify(direct["nlp_hess_l"](x, p, 0.7, lam)).full()
    assert np.max(np.abs(a - b)) <= 1e-9 * np.max(np.abs(b))

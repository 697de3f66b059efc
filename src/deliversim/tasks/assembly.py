"""IPOPT's derivatives assembled from per-sample functions (issue 17; the record is in
docs/findings/performance.md).

A phase's objective f and constraints g are cheap functions of the decision vector x, the
parameters p and per-sample quantities w_k = W(z_k): q, qd, qdd, tau and the points, from
the coordinate map and the inverse dynamics, the expensive part. Each z_k is a selection of
x and p. Differentiating the composed graph, as CasADi's nlpsol does, writes the exact
second derivatives of the inverse dynamics at every sample into one SX graph: millions of
instructions, seconds and gigabytes to build. Here W is differentiated once (its Jacobian
and the Hessian of mu . W, small per-sample Functions) and mapped over the samples; the
chain rule assembles the NLP's derivatives:

    jac_g  = G_x + G_w D              D = dW/dx, one block per sample
    grad_f = f_x + D^T f_w
    hess   = Phi_xx + Phi_xw D + D^T Phi_wx + D^T Phi_ww D + sum_k S_k^T H_W(z_k, mu_k) S_k

with Phi = sigma f + lam . g, mu = dPhi/dw and S_k the selection z_k = S_k x. The NLP is
the same one; tests/test_assembly.py checks every derivative against CasADi's own.
"""

from __future__ import annotations

import functools
import hashlib
from dataclasses import dataclass

import casadi as ca
import numpy as np

from deliversim.tasks import stored
from deliversim.tasks.compiled import compiled


@dataclass(frozen=True)
class SampleFunctions:
    """W and its derivatives, built once per per-sample Function.

    value:   (nz,) -> (nw,)
    jac_nz:  (nz,) -> (nnz_J,) the structural nonzeros of dW/dz at (jac_rows, jac_cols)
    hess_nz: (nz, mu (nw,)) -> (nnz_H,) the nonzeros of the lower triangle of
             d2 (mu . W) / dz2 at (hess_rows, hess_cols), hess_rows >= hess_cols
    """

    value: ca.Function
    jac_nz: ca.Function
    jac_rows: np.ndarray
    jac_cols: np.ndarray
    hess_nz: ca.Function
    hess_rows: np.ndarray
    hess_cols: np.ndarray
    value_sx: ca.Function  # value in CasADi's SX (value may be compiled): for symbolic calls

    @property
    def n_in(self) -> int:
        return self.value.size1_in(0)

    @property
    def n_out(self) -> int:
        return self.value.size1_out(0)


@functools.lru_cache(maxsize=64)
def sample_functions(fn: ca.Function) -> SampleFunctions:
    """Differentiate a per-sample SX Function fn: (nz,) -> (nw,) once (cached by fn), and
    compile the three (deliversim.tasks.compiled). Their names carry a hash of fn's graph:
    different bodies and maps never share a name, in a process or in the cache."""
    tag = hashlib.sha256(fn.serialize().encode()).hexdigest()[:12]
    name = f"{fn.name()}_{tag}"
    z = ca.SX.sym("z", fn.size1_in(0))
    w = fn(z)
    mu = ca.SX.sym("mu", w.shape[0])
    J = ca.jacobian(w, z)
    jr, jc = (np.asarray(a, dtype=int) for a in J.sparsity().get_triplet())
    H = ca.tril(ca.hessian(ca.dot(mu, w), z)[0])
    hr, hc = (np.asarray(a, dtype=int) for a in H.sparsity().get_triplet())
    value_sx = ca.Function(name, [z], [w])
    value, jac, hess = compiled(
        (
            value_sx,
            ca.Function(f"{name}_jac", [z], [J.nz[:] if J.nnz() else ca.SX(0, 1)]),
            ca.Function(f"{name}_hess", [z, mu], [H.nz[:] if H.nnz() else ca.SX(0, 1)]),
        )
    )
    return SampleFunctions(value, jac, jr, jc, hess, hr, hc, value_sx)


@dataclass
class SampledBlock:
    """One per-sample function evaluated at N points of a phase.

    symbols: (nw, N) SX standing for the values W(z_k) in the phase's cheap expressions.
    z_x: (nz, N) int, the decision-vector index of each input, -1 where it is a parameter;
    z_p: (nz,) (parameter name, component) of the inputs taken from p, None for x inputs.
    """

    functions: SampleFunctions
    symbols: ca.SX
    z_x: np.ndarray
    z_p: tuple

    @property
    def count(self) -> int:
        return self.z_x.shape[1]

    def z_index(self, n_x: int, p_offsets: dict[str, int]) -> np.ndarray:
        """(nz, N) indices into vertcat(x, p)."""
        idx = self.z_x.copy()
        for i, src in enumerate(self.z_p):
            if src is not None:
                idx[i, :] = n_x + p_offsets[src[0]] + src[1]
        return idx


def _nz_order(rows: np.ndarray, cols: np.ndarray, shape) -> tuple[ca.Sparsity, np.ndarray]:
    """Sparsity of unique triplets and each triplet's position among its nonzeros."""
    sp = ca.Sparsity.triplet(shape[0], shape[1], rows.tolist(), cols.tolist())
    order = np.lexsort((rows, cols))  # CasADi stores column-major
    pos = np.empty(len(rows), dtype=int)
    pos[order] = np.arange(len(rows))
    return sp, pos


@dataclass
class AssembledNLP:
    """The MX NLP and the derivative Functions that nlpsol takes as options."""

    nlp: dict
    derivatives: dict
    symbols: tuple  # (x, w, p) SX of the cheap expressions
    expressions: tuple  # (f, g) SX in those symbols
    values: tuple  # (X, W(X, P), P) MX
    blocks: list[SampledBlock]
    p_offsets: dict[str, int]

    def composed(self, expressions: list) -> list:
        """The cheap SX expressions with W(z) written in place of the block symbols: the
        direct, composed graph that CasADi would differentiate whole (for checks)."""
        x, wv, p = self.symbols
        xp = ca.vertcat(x, p)
        values = []
        for b in self.blocks:
            idx = b.z_index(x.shape[0], self.p_offsets)
            Z = ca.reshape(xp[idx.ravel(order="F").tolist()], b.functions.n_in, b.count)
            values.append(ca.vec(b.functions.value_sx.map(b.count)(Z)))
        w_of_x = ca.vertcat(*values) if values else ca.SX(0, 1)
        return ca.substitute(expressions, [wv], [w_of_x])

    def function(self, name: str, outputs: list) -> ca.Function:
        """(x, p) -> outputs, MX, of cheap SX expressions in (x, the block symbols, p)."""
        X, W, P = self.values
        return ca.Function(name, [X, P], ca.Function(f"{name}_cheap", list(self.symbols), outputs)(X, W, P))


def _cheap_derivatives(x: ca.SX, wv: ca.SX, p: ca.SX, f: ca.SX, g: ca.SX) -> list[ca.Function]:
    """[cheap_jac, cheap_hess]: the first and second derivatives of the cheap expressions in
    (x, w), with Phi = sigma f + lam . g (the module docstring's terms)."""
    sigma, lam = ca.SX.sym("sigma"), ca.SX.sym("lam", g.shape[0])
    phi = sigma * f + ca.dot(lam, g)
    phi_x, phi_w = ca.gradient(phi, x), ca.gradient(phi, wv)
    cheap_jac = ca.Function(
        "cheap_jac", [x, wv, p], [ca.gradient(f, x), ca.gradient(f, wv), ca.jacobian(g, x), ca.jacobian(g, wv)]
    )
    cheap_hess = ca.Function(
        "cheap_hess",
        [x, wv, p, sigma, lam],
        # hessian() colours symmetrically: 0.1 s where jacobian(phi_x, x) took 2.6 s (the
        # duration's dense row and column in a transition)
        [ca.hessian(phi, x)[0], ca.jacobian(phi_x, wv), ca.hessian(phi, wv)[0], phi_w],
    )
    return [cheap_jac, cheap_hess]


def assemble(x: ca.SX, p: ca.SX, f, g, blocks: list[SampledBlock], p_offsets: dict[str, int]) -> AssembledNLP:
    """The NLP min f s.t. g, with the block symbols standing for W(z), as an MX NLP whose
    Jacobian, gradient and Hessian of the Lagrangian are assembled as in the module docstring."""
    nx = x.shape[0]
    wv = ca.vertcat(*[ca.vec(b.symbols) for b in blocks]) if blocks else ca.SX(0, 1)
    nwv = wv.shape[0]
    cheap_fg = ca.Function("cheap_fg", [x, wv, p], [f, g])
    cheap_jac, cheap_hess = stored.derived(cheap_fg, lambda: _cheap_derivatives(x, wv, p, f, g))

    X, P = ca.MX.sym("x", nx), ca.MX.sym("p", p.shape[0])
    XP = ca.vertcat(X, P)
    Z, W, W_sx, J_all, d_rows, d_cols, d_src = [], [], [], [], [], [], []
    w_off, j_off = 0, 0
    for b in blocks:
        fn, N = b.functions, b.count
        idx = b.z_index(nx, p_offsets)
        Zb = ca.reshape(XP[idx.ravel(order="F").tolist()], fn.n_in, N)
        Z.append(Zb)
        W.append(ca.vec(fn.value.map(N)(Zb)))
        W_sx.append(ca.vec(fn.value_sx.map(N)(Zb)))
        J_all.append(ca.vec(fn.jac_nz.map(N)(Zb)))
        k = np.repeat(np.arange(N), len(fn.jac_rows))
        t = np.tile(np.arange(len(fn.jac_rows)), N)
        cols = idx[fn.jac_cols[t], k]
        keep = cols < nx
        d_rows.append(w_off + k[keep] * fn.n_out + fn.jac_rows[t][keep])
        d_cols.append(cols[keep])
        d_src.append(j_off + k[keep] * len(fn.jac_rows) + t[keep])
        w_off += fn.n_out * N
        j_off += len(fn.jac_rows) * N
    w_mx = ca.vertcat(*W) if W else ca.MX(0, 1)
    f_mx, g_mx = cheap_fg(X, w_mx, P)
    if blocks:
        rows, cols, src = (np.concatenate(a) for a in (d_rows, d_cols, d_src))
        sp_D, pos = _nz_order(rows, cols, (nwv, nx))
        sel = np.empty(len(src), dtype=int)
        sel[pos] = src
        D = ca.MX(sp_D, ca.vertcat(*J_all)[sel.tolist()])
    else:
        D = ca.MX(nwv, nx)

    fx, fw, gx, gw = cheap_jac(X, w_mx, P)
    grad_f = ca.Function("nlp_grad_f", [X, P], [f_mx, fx + ca.mtimes(D.T, fw)], ["x", "p"], ["f", "grad_f_x"])
    jac_g = ca.Function("nlp_jac_g", [X, P], [g_mx, gx + ca.mtimes(gw, D)], ["x", "p"], ["g", "jac_g_x"])

    SIG, LAM = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", g.shape[0])
    hxx, hxw, hww, mu = cheap_hess(X, w_mx, P, SIG, LAM)
    cross = ca.mtimes(hxw, D)
    H = hxx + cross + cross.T + ca.mtimes(D.T, ca.mtimes(hww, D))
    h_rows, h_cols, h_src, H_all = [], [], [], []
    w_off, h_off = 0, 0
    for b, Zb in zip(blocks, Z, strict=True):
        fn, N = b.functions, b.count
        nh = len(fn.hess_rows)
        if nh:
            idx = b.z_index(nx, p_offsets)
            mu_b = ca.reshape(mu[w_off : w_off + fn.n_out * N], fn.n_out, N)
            H_all.append(ca.vec(fn.hess_nz.map(N)(Zb, mu_b)))
            k = np.repeat(np.arange(N), nh)
            t = np.tile(np.arange(nh), N)
            r, c = idx[fn.hess_rows[t], k], idx[fn.hess_cols[t], k]
            keep = (r < nx) & (c < nx)
            r, c, s = r[keep], c[keep], h_off + k[keep] * nh + t[keep]
            off = r != c  # the lower triangle's entries go to both halves
            h_rows += [r, c[off]]
            h_cols += [c, r[off]]
            h_src += [s, s[off]]
            h_off += nh * N
        w_off += fn.n_out * N
    if H_all:
        rows, cols, src = (np.concatenate(a) for a in (h_rows, h_cols, h_src))
        key = cols * nx + rows
        uniq, inverse = np.unique(key, return_inverse=True)
        sp_H, pos = _nz_order(uniq % nx, uniq // nx, (nx, nx))
        A = ca.DM(ca.Sparsity.triplet(len(uniq), h_off, pos[inverse].tolist(), src.tolist()), 1.0)
        H = H + ca.MX(sp_H, ca.mtimes(A, ca.vertcat(*H_all)))
    hess = ca.Function(
        "nlp_hess_l", [X, P, SIG, LAM], [ca.triu(H)], ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"]
    )
    # nlpsol differentiates its NLP graph for a few Functions of its own (nlp_grad), which
    # compiled Functions cannot take part in: the NLP itself calls the SX values.
    f_sx, g_sx = cheap_fg(X, ca.vertcat(*W_sx) if W_sx else ca.MX(0, 1), P)
    nlp = {"x": X, "p": P, "f": f_sx, "g": g_sx}
    derivatives = {"grad_f": grad_f, "jac_g": jac_g, "hess_lag": hess}
    return AssembledNLP(nlp, derivatives, (x, wv, p), (f, g), (X, w_mx, P), blocks, p_offsets)

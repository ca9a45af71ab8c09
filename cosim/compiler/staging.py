"""Stages of a model with linear blocks solved numerically at run time.

The model is cut at each numeric linear block ``A z = b``. Stage k is a CasADi function of the
knowns and of the values ``ph`` of every implicit block solved before it; it runs the Newton
iterations of the nonlinear blocks between the previous cut and this one, and returns their
solutions ``nl``, their residuals ``res``, and the block's dense matrix ``A`` and right-hand side
``b``. The generated driver (:mod:`cosim.compiler.driver`) factorises ``A`` (dense LU with partial
pivoting, ``c/dense_lu.c``; a pivot below n eps max|A| sets the block's singular flag, which the
FMU reports by the block's name) and appends ``nl`` and ``z`` to ``ph``. The final stage returns
``dx``, ``w`` and the residuals of the nonlinear blocks after the last cut.

Each stage also computes, in the same SX function as ``A`` and ``b``, every unknown that needs
no later block (the entries of M(q) that are also model variables, say), so that shared terms
are evaluated once; they travel in ``ph`` too.

Forward derivatives: stage k's ``fwd`` function returns ``d nl`` and ``r = d(b - A z)`` along the
seeds with ``z`` held fixed, so that ``dz = A^-1 r`` (from ``A dz + dA z = db``) reuses the
factorisation of the nominal solve.
"""

from dataclasses import dataclass

import casadi as ca

from cosim.compiler.causalize import newton_solver
from cosim.compiler.sxopt import fold_odd_even

__all__ = ["Stage", "Staged", "build_stages"]


@dataclass
class Stage:
    """One numeric linear block and the nonlinear blocks solved just before it.

    ``fun(t, x, u, p, wg, ph) -> (out, res, A, b)`` with ``out = [nl; pre]`` (``n_nl`` values:
    the nonlinear solutions, then the unknowns computed ahead);
    ``fwd(t, x, u, p, wg, ph, z, seed_x, seed_u, d_ph) -> (d_out, r)``.
    ``n_ph``: size of the ``ph`` it reads; ``size``: the block's; ``label``: its singular-matrix
    message; ``res_labels``: failure message of each residual.
    """

    fun: ca.Function
    fwd: ca.Function
    n_ph: int
    n_nl: int
    size: int
    label: str
    res_labels: list


@dataclass
class Staged:
    """The stages, then the final function ``(t, x, u, p, wg, ph) -> (dx, w, res)`` and its
    forward derivative ``(t, x, u, p, wg, ph, seed_x, seed_u, d_ph) -> (d_dx, d_w)``."""

    stages: list
    final: ca.Function
    final_fwd: ca.Function
    n_ph: int
    final_labels: list

    def residual_labels(self):
        """Failure message of each entry of the driver's ``res``: stage by stage, each stage's
        nonlinear residuals then its singular-matrix flag, then the final residuals."""
        labels = []
        for st in self.stages:
            labels += st.res_labels + [st.label]
        return labels + self.final_labels


class _Builder:
    """Builds the stages. ``ph`` holds, in order, for each stage: the solutions of its nonlinear
    blocks, the unknowns it computes ahead (``pre``: those that need no later block, evaluated
    in the same SX function as the matrix, so shared terms such as the entries of M(q) are
    computed once), and the solution of its linear block."""

    def __init__(self, explicit, flat):
        e = explicit
        self.known_sx = [flat.t, flat.x, flat.u, flat.p, flat.pc]
        n_p = e.p.numel() + e.pc.numel()
        self.p_all = ca.MX.sym("p_all", n_p)
        p_in, pc_in = self.p_all[: e.p.numel()], self.p_all[e.p.numel():]
        self.t, self.x, self.u, self.wg = ca.MX.sym("t"), ca.MX.sym("x", e.x.shape), \
            ca.MX.sym("u", e.u.shape), ca.MX.sym("wg", e.wg.shape)
        self.known_mx = [self.t, self.x, self.u, p_in, pc_in]
        self.seed_x, self.seed_u = ca.MX.sym("seed_x", e.x.shape), ca.MX.sym("seed_u", e.u.shape)
        self.zg = ca.vertcat(ca.MX.zeros(flat.dx.numel()), self.wg)
        self.z_sx = e.z_sx
        self.level = _levels(e.z_sx, e.implicit)
        self.ph_sx = []
        self.layout = []  # (key, size): ("block", k) or ("pre", [z indices]) in ph order
        self.pre = []     # z indices already computed by a stage
        self.stages = []
        self._new_stage()

    def _new_stage(self):
        n_ph = sum(size for _, size in self.layout)
        self.ph_in = ca.MX.sym("ph", n_ph)
        self.d_ph = ca.MX.sym("d_ph", n_ph)
        self.vals, self.pre_vals, offset = [], [], 0
        for key, size in self.layout:
            part = self.ph_in[offset:offset + size]
            (self.vals if key[0] == "block" else self.pre_vals).append(part)
            offset += size
        self.nl, self.res, self.labels = [], [], []

    def _inputs(self):
        return [self.t, self.x, self.u, self.p_all, self.wg, self.ph_in]

    def _jtimes(self, expr):
        wrt = ca.vertcat(self.x, self.u, self.ph_in)
        return ca.densify(ca.jtimes(expr, wrt, ca.vertcat(self.seed_x, self.seed_u, self.d_ph)))

    def nonlinear(self, k, block):
        g, rf = newton_solver(k, block, self.known_sx, self.ph_sx)
        prev = ca.vertcat(*self.known_mx, *self.vals)
        sol = rf(ca.vertcat(*[self.zg[j] for j in block.unknowns]), prev)
        self.res.append(g(sol, prev))
        self.labels += [block.failure()] * block.ph.numel()
        self.ph_sx.append(block.ph)
        self.layout.append((("block", k), block.ph.numel()))
        self.vals.append(sol)
        self.nl.append(sol)

    def linear(self, k, block):
        done = set(self.pre)
        ahead = [j for j in range(self.z_sx.numel()) if j not in done and self.level[j] < k]
        z_ahead = ca.vertcat(*[self.z_sx[j] for j in ahead]) if ahead else ca.SX(0, 1)
        # common subexpressions merged (q_i - q_j of M and of c), and cos(q_j - q_i),
        # sin(q_j - q_i) taken from cos(q_i - q_j), sin(q_i - q_j): half the trigonometry
        outputs = ca.cse([block.matrix, block.rhs, z_ahead])
        fab = fold_odd_even(ca.Function(f"linear{k}", [ca.vertcat(*self.known_sx, *self.ph_sx)], outputs))
        a_mx, b_mx, pre_mx = (ca.densify(v) for v in fab(ca.vertcat(*self.known_mx, *self.vals)))
        out = ca.vertcat(*self.nl, pre_mx)
        res = ca.vertcat(*self.res) if self.res else ca.MX(0, 1)
        name = f"stage{len(self.stages)}"
        fun = ca.Function(name, self._inputs(), [out, res, a_mx, b_mx])
        z = ca.MX.sym("z", block.ph.numel())
        fwd = ca.Function(name + "_fwd", self._inputs() + [z, self.seed_x, self.seed_u, self.d_ph],
                          [self._jtimes(out), self._jtimes(b_mx - ca.mtimes(a_mx, z))])
        self.stages.append(Stage(fun, fwd, self.ph_in.numel(), out.numel(), block.ph.numel(),
                                 block.failure(), self.labels))
        self.layout.append((("pre", ahead), len(ahead)))
        self.pre += ahead
        self.ph_sx.append(block.ph)
        self.layout.append((("block", k), block.ph.numel()))
        self._new_stage()

    def final(self, n_dx):
        done = set(self.pre)
        rest = [j for j in range(self.z_sx.numel()) if j not in done]
        z_rest = ca.vertcat(*[self.z_sx[j] for j in rest]) if rest else ca.SX(0, 1)
        fz = ca.Function("explicit", self.known_sx + self.ph_sx, [z_rest])
        z_all = ca.vertcat(*self.pre_vals, fz(*self.known_mx, *self.vals))
        order = {j: i for i, j in enumerate(self.pre + rest)}
        z_mx = ca.densify(z_all[[order[j] for j in range(self.z_sx.numel())]])
        dx, w = z_mx[:n_dx], z_mx[n_dx:]
        res = ca.vertcat(*self.res) if self.res else ca.MX(0, 1)
        final = ca.Function("final", self._inputs(), [dx, w, res])
        d = self._jtimes(ca.vertcat(dx, w))
        final_fwd = ca.Function("final_fwd", self._inputs() + [self.seed_x, self.seed_u, self.d_ph],
                                [d[:n_dx], d[n_dx:]])
        return final, final_fwd


def _levels(z_sx, implicit):
    """For each unknown, the index of the last implicit block it depends on (-1: none)."""
    level = [-1] * z_sx.numel()
    if not implicit:
        return level
    ph = ca.vertcat(*[b.ph for b in implicit])
    owner = [k for k, b in enumerate(implicit) for _ in range(b.ph.numel())]
    rows, cols = ca.jacobian_sparsity(z_sx, ph).get_triplet()
    for r, c in zip(rows, cols):
        level[r] = max(level[r], owner[c])
    return level


def build_stages(flat, explicit):
    """Split an :class:`ExplicitModel` with numeric linear blocks into :class:`Stage` s.

    Returns
    -------
    Staged
    """
    b = _Builder(explicit, flat)
    for k, block in enumerate(explicit.implicit):
        if block.kind == "nonlinear":
            b.nonlinear(k, block)
        else:
            b.linear(k, block)
    final, final_fwd = b.final(flat.dx.numel())
    return Staged(b.stages, final, final_fwd, b.ph_in.numel(), b.labels)

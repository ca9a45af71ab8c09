"""Causalization: from residuals F(t, x, dx, w, u, p) = 0 to explicit dx(t, x, u, p), w(...).

Steps
-----
1. incidence of the unknowns z = [dx; w] in the equations (sparsity of dF/dz);
2. maximum bipartite matching equation <-> unknown (scipy.sparse.csgraph);
3. strongly connected components in dependency order (Tarjan): block lower triangular form;
4. each block solved in turn: symbolically when it is linear in its own unknowns (or, above a
   size given by the caller, numerically at run time: dense LU in the generated code, see
   :mod:`cosim.compiler.staging`), else by a generated Newton iteration (CasADi
   ``fast_newton``, which code-generates to plain C).

Diagnostics name counts, equations and variables: unbalanced, structurally singular,
numerically singular (generic rank test) and higher-index models are reported, not crashed on.
"""

from dataclasses import dataclass, field

import casadi as ca
import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import maximum_bipartite_matching

from cosim.errors import HigherIndexError, SingularModelError, StructureError, UnbalancedModelError
from cosim.numerics import numerical_rank

__all__ = ["ExplicitModel", "ImplicitBlock", "causalize", "newton_solver"]

NEWTON_TOL = 1e-12
GENERIC_POINTS = 3


@dataclass
class ExplicitModel:
    """Explicit model in MX: ``dx``, ``w`` and the nonlinear-block residuals ``res``.

    All are expressions of the MX symbols ``t, x, u, p, pc, wg`` (``wg``: the guess for the
    algebraic unknowns, used as the Newton start value). ``blocks`` lists the block sizes and
    whether each is linear, for reports. ``implicit`` lists the blocks solved at run time
    (nonlinear, and linear ones solved numerically: in ``dx`` and ``w`` these are MX linear
    solves), ``z_sx`` the unknowns ``[dx; w]`` as SX expressions of the knowns and of the
    implicit blocks' placeholders, for code generation (:mod:`cosim.compiler.staging`).
    """

    t: ca.MX
    x: ca.MX
    u: ca.MX
    p: ca.MX
    pc: ca.MX
    wg: ca.MX
    dx: ca.MX
    w: ca.MX
    res: ca.MX
    blocks: list
    implicit: list = field(default_factory=list)
    z_sx: ca.SX = None

    @property
    def numeric_blocks(self):
        """The linear blocks solved numerically at run time."""
        return [b for b in self.implicit if b.kind == "linear"]

    def residual_labels(self):
        """For each entry of ``res``, the failure message of its (nonlinear) block."""
        return [b.failure() for b in self.implicit if b.kind == "nonlinear" for _ in b.names]


def _eq_text(expr, limit=90):
    text = str(expr)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _incidence(residuals, z):
    sp = ca.jacobian(residuals, z).sparsity()
    rows, cols = sp.get_triplet()
    return csr_matrix((np.ones(len(rows)), (rows, cols)), shape=(residuals.numel(), z.numel()))


def _check_balance(n_eq, names):
    if n_eq != len(names):
        raise UnbalancedModelError(
            f"unbalanced model: {n_eq} equation(s) for {len(names)} unknown(s) "
            f"({'too many equations' if n_eq > len(names) else 'too few equations'}); "
            f"unknowns: {', '.join(names)}")


def _match(incidence, residuals, names):
    empty = [int(i) for i in np.flatnonzero(np.diff(incidence.indptr) == 0)]
    if empty:
        eqs = "; ".join(f"equation {i + 1}: {_eq_text(residuals[i])} = 0" for i in empty)
        raise HigherIndexError(
            f"higher-index model: {eqs} involves no derivative or algebraic unknown "
            "(it constrains states, inputs or parameters only); index reduction is not supported")
    var_of_eq = maximum_bipartite_matching(incidence, perm_type="column")
    unmatched_eqs = [i for i, v in enumerate(var_of_eq) if v < 0]
    if unmatched_eqs:
        matched = set(int(v) for v in var_of_eq if v >= 0)
        unmatched_vars = [names[j] for j in range(len(names)) if j not in matched]
        eqs = "; ".join(f"equation {i + 1}: {_eq_text(residuals[i])} = 0" for i in unmatched_eqs)
        raise SingularModelError(
            f"structurally singular model: no unknown left for {eqs}; "
            f"unknowns no equation determines: {', '.join(unmatched_vars)}")
    return var_of_eq


def _tarjan(n, successors):
    """Strongly connected components, each emitted after all components it depends on."""
    index, low, on_stack, stack, order = {}, {}, set(), [], []
    counter = 0
    for root in range(n):
        if root in index:
            continue
        work = [(root, iter(successors[root]))]
        index[root] = low[root] = counter; counter += 1
        stack.append(root); on_stack.add(root)
        while work:
            node, it = work[-1]
            nxt = next(it, None)
            if nxt is None:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[node])
                if low[node] == index[node]:
                    comp = []
                    while True:
                        v = stack.pop(); on_stack.discard(v); comp.append(v)
                        if v == node:
                            break
                    order.append(sorted(comp))
            elif nxt not in index:
                index[nxt] = low[nxt] = counter; counter += 1
                stack.append(nxt); on_stack.add(nxt)
                work.append((nxt, iter(successors[nxt])))
            elif nxt in on_stack:
                low[node] = min(low[node], index[nxt])
    return order


def sort_blocks(incidence, var_of_eq):
    """Blocks (lists of equation indices) in solving order."""
    eq_of_var = {int(v): i for i, v in enumerate(var_of_eq)}
    ptr, ind = incidence.indptr, incidence.indices
    successors = [[eq_of_var[int(j)] for j in ind[ptr[i]:ptr[i + 1]] if eq_of_var[int(j)] != i]
                  for i in range(incidence.shape[0])]
    return _tarjan(incidence.shape[0], successors)


def _trivially_regular(jac):
    """A scalar block whose coefficient is a nonzero constant needs no generic-point test."""
    return jac.numel() == 1 and jac.nnz() == 1 and jac.is_constant() and float(jac) != 0.0


# a block Jacobian row whose norm at a generic point (every argument of order one, drawn from
# +-[0.5, 1.5]) is at most this is rounding noise, not an equation that depends on the unknowns:
# an entry that cancels to zero in exact arithmetic leaves ~1e-16 x its terms (checked: 2.2e-16
# for (b + p)^2 - b^2 - 2 p b - p^2); a genuine entry this small would need a coefficient below
# 1e-12 written into the model, and is then reported as singular
NOISE_FLOOR = 1e-12


def _generic_rank_check(jac, args, eqs, names):
    """Raise when the block Jacobian is singular at every one of a few random generic points."""
    if _trivially_regular(jac):
        return
    fun = ca.Function("jac_block", args, [jac])
    rng = np.random.default_rng(12345)
    finite = 0
    for _ in range(GENERIC_POINTS):
        point = [rng.uniform(0.5, 1.5, a.shape) * np.sign(rng.uniform(-1, 1, a.shape)) for a in args]
        mat = np.array(fun(*point))
        if not np.all(np.isfinite(mat)):
            continue
        finite += 1
        if numerical_rank(mat, floor=NOISE_FLOOR)[0] == mat.shape[1]:
            return
    unknowns, equations = ", ".join(names), ", ".join(str(e + 1) for e in eqs)
    if not finite:
        raise SingularModelError(
            f"equations {equations} cannot be checked for {unknowns}: their Jacobian is NaN or Inf at "
            f"{GENERIC_POINTS} generic points (a sqrt or log of a negative value?)")
    raise SingularModelError(
        f"singular model: equations {equations} cannot be solved for {unknowns} (their Jacobian is "
        f"rank deficient at generic points)")


@dataclass
class ImplicitBlock:
    """A block whose solution stands in the explicit expressions as placeholder symbols ``ph``.

    ``kind`` is ``"nonlinear"`` (``residual(ph) = 0``, solved by Newton) or ``"linear"``
    (``matrix ph = rhs``, solved numerically at run time). ``number`` is the block's 1-based
    position in the solving order, ``names`` its unknowns.
    """

    kind: str
    number: int
    names: list
    unknowns: list
    ph: ca.SX
    residual: ca.SX = None
    matrix: ca.SX = None
    rhs: ca.SX = None

    def failure(self):
        """What the FMU reports when the block cannot be solved at run time."""
        what = "did not converge" if self.kind == "nonlinear" else "is singular"
        return f"{self.kind} block {self.number} ({', '.join(self.names)}) {what}"


class _BlockSolver:
    """Solves blocks in order, keeping every solved unknown as an SX expression of the knowns
    and of placeholder symbols that stand for the solutions of implicit blocks (nonlinear ones,
    and linear ones of at least ``numeric_min`` unknowns)."""

    def __init__(self, flat, incidence, numeric_min=None):
        self.flat = flat
        self.incidence = incidence
        self.numeric_min = numeric_min
        self.z = ca.vertcat(flat.dx, flat.w)
        self.knowns = [flat.t, flat.x, flat.u, flat.p, flat.pc]
        self.solved = [None] * self.z.numel()
        self.implicit = []
        self.blocks = []

    def _used(self, eqs, unknowns):
        """Indices of the unknowns of earlier blocks that the block's equations contain."""
        ind = self.incidence
        used = {int(j) for i in eqs for j in ind.indices[ind.indptr[i]:ind.indptr[i + 1]]}
        return sorted(used - set(unknowns))

    def solve(self, eqs, unknowns, names):
        """Solve one block; derivatives are taken on the block's own (small) equations and the
        earlier unknowns substituted after, so the cost does not grow with the model."""
        zb = ca.vertcat(*[self.z[j] for j in unknowns])
        fo = ca.vertcat(*[self.flat.residuals[i] for i in eqs])
        jo = ca.jacobian(fo, zb)
        used = self._used(eqs, unknowns)
        z_used = ca.vertcat(*[self.z[j] for j in used]) if used else ca.SX(0, 1)
        e_used = ca.vertcat(*[self.solved[j] for j in used]) if used else ca.SX(0, 1)
        jb = ca.substitute(jo, z_used, e_used) if used else jo
        block_names = [names[j] for j in unknowns]
        args = self.knowns + [b.ph for b in self.implicit] + [zb]
        _generic_rank_check(jb, args, eqs, block_names)
        number = len(self.blocks) + 1
        linear = not ca.depends_on(jo, zb)
        at = ca.SX.zeros(zb.shape) if linear else ca.SX.sym(f"nl{number}", zb.numel())
        fb = ca.substitute(fo, ca.vertcat(zb, z_used), ca.vertcat(at, e_used))
        if linear and (self.numeric_min is None or zb.numel() < self.numeric_min):
            sol = -fb / jb if zb.numel() == 1 else -ca.solve(jb, fb)
        elif linear:
            sol = ca.SX.sym(f"lin{number}", zb.numel())
            self.implicit.append(ImplicitBlock("linear", number, block_names, list(unknowns), sol,
                                               matrix=jb, rhs=-fb))
        else:
            sol = at
            self.implicit.append(ImplicitBlock("nonlinear", number, block_names, list(unknowns), sol,
                                               residual=fb))
        self.blocks.append((len(eqs), linear))
        for k, j in enumerate(unknowns):
            self.solved[j] = sol[k]


def newton_solver(k, block, known_sx, ph_sx):
    """The residual function and the generated Newton iteration (``fast_newton``) of a block."""
    g = ca.Function(f"block{k}", [block.ph, ca.vertcat(*known_sx, *ph_sx)], [block.residual])
    rf = ca.rootfinder(f"newton{k}", "fast_newton", g,
                       {"abstol": NEWTON_TOL, "abstolStep": NEWTON_TOL, "max_iter": 100})
    return g, rf


def _to_mx(flat, solver, n_dx):
    """Build the MX graph: rootfinders for nonlinear blocks, MX linear solves for the numeric
    linear ones, then the explicit expressions."""
    mx = {k: ca.MX.sym(k, getattr(flat, k).shape) for k in ("x", "u", "p", "pc")}
    mx["t"] = ca.MX.sym("time")
    mx["wg"] = ca.MX.sym("wg", flat.w.numel())
    zg = ca.vertcat(ca.MX.zeros(n_dx), mx["wg"])
    known_sx = [flat.t, flat.x, flat.u, flat.p, flat.pc]
    known_mx = [mx[k] for k in ("t", "x", "u", "p", "pc")]
    ph_sx, ph_mx, residuals = [], [], []
    for k, block in enumerate(solver.implicit):
        prev = ca.vertcat(*known_mx, *ph_mx)
        if block.kind == "nonlinear":
            g, rf = newton_solver(k, block, known_sx, ph_sx)
            sol = rf(ca.vertcat(*[zg[j] for j in block.unknowns]), prev)
            residuals.append(g(sol, prev))
        else:
            fab = ca.Function(f"linear{k}", [ca.vertcat(*known_sx, *ph_sx)], [block.matrix, block.rhs])
            a_mx, b_mx = fab(prev)
            sol = ca.solve(a_mx, b_mx)
        ph_sx.append(block.ph)
        ph_mx.append(sol)
    z_expr = ca.vertcat(*solver.solved)
    fz = ca.Function("explicit", known_sx + ph_sx, [z_expr])
    z_mx = fz(*known_mx, *ph_mx)
    res = ca.vertcat(*residuals) if residuals else ca.MX.zeros(0, 1)
    return mx, z_mx, res


def causalize(flat, numeric_min=None):
    """Solve the residual equations of a :class:`FlatModel` for ``dx`` and ``w``.

    Parameters
    ----------
    flat : FlatModel
    numeric_min : int, optional
        Linear blocks of at least this many unknowns are left to a numeric solve at run time
        (see ``implicit``); None (the default) solves every linear block symbolically.

    Returns
    -------
    ExplicitModel

    Raises
    ------
    UnbalancedModelError, SingularModelError, HigherIndexError
    """
    try:
        return _causalize(flat, numeric_min)
    except StructureError as exc:
        raise type(exc)(f"{flat.class_name}: {exc}") from None


def _causalize(flat, numeric_min):
    names = [v.name for v in flat.derivatives + flat.algebraics]
    z = ca.vertcat(flat.dx, flat.w)
    _check_balance(flat.residuals.numel(), names)
    if z.numel() == 0:
        empty = ca.MX.zeros(0, 1)
        mx = {k: ca.MX.sym(k, getattr(flat, k).shape) for k in ("x", "u", "p", "pc")}
        return ExplicitModel(ca.MX.sym("time"), mx["x"], mx["u"], mx["p"], mx["pc"],
                             ca.MX.sym("wg", 0), empty, empty, empty, [])
    incidence = _incidence(flat.residuals, z)
    var_of_eq = _match(incidence, flat.residuals, names)
    solver = _BlockSolver(flat, incidence, numeric_min)
    for block in sort_blocks(incidence, var_of_eq):
        solver.solve(block, [int(var_of_eq[i]) for i in block], names)
    n_dx = flat.dx.numel()
    mx, z_mx, res = _to_mx(flat, solver, n_dx)
    return ExplicitModel(mx["t"], mx["x"], mx["u"], mx["p"], mx["pc"], mx["wg"],
                         z_mx[:n_dx, 0], z_mx[n_dx:, 0], res, solver.blocks, solver.implicit,
                         ca.vertcat(*solver.solved))

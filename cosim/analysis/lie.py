"""Input-affine form x' = f(x) + g(x) u, y = h(x) of a Modelica model, Lie derivatives, relative orders.

The system is taken from the same source as the FMU: the class is flattened and causalized by
the project's compiler and the explicit right-hand side expanded to CasADi SX, a function of the
state x and of the free parameters p (calculated parameters are substituted by their
expressions). Then ``f = dx(x, 0)``, ``g = d dx / du`` and ``h`` = the declared output variables.

Generic ranks and zero tests are numeric at ``N_POINTS`` random states (uniform in [-1, 1], the
parameters at their Modelica values), with scale-free tolerances: an entry L_g lambda is zero
when |d lambda . g_j| <= ZERO_TOL |d lambda| |g_j| at every point, and a rank counts singular
values above RANK_TOL times the largest one after the rows have been scaled to unit length
(:mod:`cosim.numerics`, the one rank of the project, where that tolerance is justified).
The gaps actually seen are reported by :func:`generic_rank` (``margin``) so a test can check
that the decision is far from the threshold.
"""

from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from cosim.errors import AnalysisError, StructureError
from cosim.numerics import RANK_TOL
from cosim.numerics import generic_rank as numerical_generic_rank

__all__ = ["AnalysisError", "AffineSystem", "affine_system", "lie", "lie_covector", "generic_rank",
           "relative_orders", "theorem1", "N_POINTS", "ZERO_TOL", "RANK_TOL"]

N_POINTS = 4
ZERO_TOL = 1e-9
SEED = 20261213


@dataclass
class AffineSystem:
    """x' = f(x) + g(x) u, y = h(x) in SX, with names, parameter values and generic points."""

    name: str
    x: ca.SX
    p: ca.SX
    f: ca.SX
    g: ca.SX
    h: ca.SX
    state_names: list
    input_names: list
    output_names: list
    p_values: np.ndarray
    points: np.ndarray = field(default=None)
    param_names: list = field(default_factory=list)

    @property
    def n(self):
        """State dimension."""
        return self.x.numel()

    @property
    def m(self):
        """Number of inputs (= number of outputs)."""
        return self.g.shape[1]

    def evaluate(self, expr):
        """Numeric values of the SX ``expr`` at every generic point: array (N_POINTS, *expr.shape)."""
        fun = ca.Function("e", [self.x, self.p], [ca.SX(expr)])
        return np.array([np.array(fun(pt, self.p_values)) for pt in self.points])


def _flat_and_explicit(class_name, library):
    from cosim.compiler.causalize import causalize
    from cosim.compiler.frontend import flatten_class
    from cosim.compiler.library import parse_library

    flat = flatten_class(library if library is not None else parse_library(), class_name)
    return flat, causalize(flat)


def _sx_right_hand_side(flat, em):
    """dx and w as SX of fresh symbols (x, u, p); calculated parameters substituted."""
    fun = ca.Function("rhs", [em.t, em.x, em.u, em.p, em.pc, em.wg], [em.dx, em.w]).expand()
    x = ca.SX.sym("x", em.x.numel())
    u = ca.SX.sym("u", em.u.numel())
    p = ca.SX.sym("p", em.p.numel())
    pc = ca.Function("pc", [flat.p], [flat.pc_values])(p) if em.pc.numel() else ca.SX(0, 1)
    dx, w = fun(0, x, u, p, pc, ca.DM.zeros(em.wg.numel()))
    return x, u, p, dx, w


def _outputs(flat, w, x, outputs):
    """h(x): the declared variables named ``outputs`` (or ``outputs[i]``), among algebraics or states."""
    alg = [v.name for v in flat.algebraics]
    states = [v.name for v in flat.states]
    names = [n for n in alg + states if n == outputs or n.startswith(outputs + "[")]
    if not names:
        raise AnalysisError(f"{flat.class_name}: no output variable '{outputs}' (algebraics: {', '.join(alg)})")
    h = [w[alg.index(n)] if n in alg else x[states.index(n)] for n in names]
    return ca.vertcat(*h), names


def affine_system(class_name, outputs="y", library=None):
    """The input-affine system of a Modelica class, checked to be of elastic-joint form.

    Parameters
    ----------
    class_name : str
        Modelica class, e.g. ``"FlexArms.ElasticJoint.HybridPlanar"``.
    outputs : str
        Name of the output vector variable (default ``y``: the link positions).
    library : optional
        A parsed library (:func:`cosim.compiler.library.parse_library`); default the project's.

    Raises
    ------
    AnalysisError
        Not input-affine, output count != input count, outputs depending on u or on velocities,
        or states not in position / velocity pairs with q' = dq.
    """
    flat, em = _flat_and_explicit(class_name, library)
    x, u, p, dx, w = _sx_right_hand_side(flat, em)
    h, out_names = _outputs(flat, w, x, outputs)
    sysname = f"{class_name}"
    if u.numel() == 0 or h.numel() != u.numel():
        raise AnalysisError(f"{sysname}: {h.numel()} outputs ({', '.join(out_names)}) but {u.numel()} "
                            "inputs; the analysis needs a square system (as many outputs as inputs)")
    g = ca.jacobian(dx, u)
    if ca.depends_on(g, u):
        raise AnalysisError(f"{sysname}: the dynamics are not affine in the inputs "
                            f"({', '.join(v.name for v in flat.inputs)})")
    if ca.depends_on(h, u):
        raise AnalysisError(f"{sysname}: the outputs {', '.join(out_names)} depend on the inputs")
    f = ca.substitute(dx, u, ca.SX.zeros(u.numel()))
    values = np.array([float(v.start) for v in flat.parameters]) if flat.parameters else np.zeros(0)
    rng = np.random.default_rng(SEED)
    system = AffineSystem(sysname, x, p, f, g, h, [v.name for v in flat.states],
                          [v.name for v in flat.inputs], out_names, values,
                          rng.uniform(-1.0, 1.0, size=(N_POINTS, x.numel())),
                          [v.name for v in flat.parameters])
    _check_elastic_joint_form(system)
    return system


def _check_elastic_joint_form(system):
    """States in pairs (q, dq) with q' = dq exactly, g zero on positions, h a function of positions."""
    n, name = system.n, system.name
    symbols = {str(system.x[j]): j for j in range(n)}
    velocity_of = {}
    for i in range(n):
        fi = system.f[i]
        if fi.is_symbolic() and str(fi) in symbols and system.g[i, :].nnz() == 0:
            velocity_of[i] = symbols[str(fi)]
    positions = sorted(velocity_of)
    velocities = sorted(velocity_of.values())
    if 2 * len(positions) != n or sorted(positions + velocities) != list(range(n)):
        raise AnalysisError(f"{name}: not of elastic-joint (mechanical) form: the states "
                            f"{', '.join(system.state_names)} are not pairs (q, dq) with der(q) = dq")
    vel = ca.vertcat(*[system.x[j] for j in velocities])
    if ca.depends_on(system.h, vel):
        raise AnalysisError(f"{name}: the outputs {', '.join(system.output_names)} depend on velocities")


def lie(phi, vector, x):
    """L_vector phi for a scalar (or column) SX ``phi`` and a vector field column ``vector``."""
    return ca.jtimes(phi, x, vector)


def lie_covector(omega, vector, jac_vector, x):
    """L_vector omega = (d omega^T/dx vector)^T + omega d vector/dx for a row covector field."""
    return ca.jtimes(omega.T, x, vector).T + ca.mtimes(omega, jac_vector)


def _is_zero_pairing(system, dlam, gcol):
    """True when dlam . gcol vanishes at every generic point (scale-free, see ZERO_TOL)."""
    vals = system.evaluate(ca.vertcat(ca.mtimes(dlam, gcol), ca.norm_2(dlam), ca.norm_2(gcol)))
    return bool(np.all(np.abs(vals[:, 0, 0]) <= ZERO_TOL * (vals[:, 1, 0] * vals[:, 2, 0] + 1e-300)))


def generic_rank(system, rows):
    """Generic rank of the SX matrix ``rows`` (rows scaled to unit length), and the decision margin.

    Returns
    -------
    rank : int
        The largest rank found over the generic points (points that disagree lower it only at
        non-generic points, which random draws avoid with probability one).
    margin : float
        Smallest ratio (kept singular value / RANK_TOL threshold) or (threshold / dropped
        value) over the points: > 1e3 means a clear decision.
    """
    return numerical_generic_rank(system.evaluate(rows))


def relative_orders(system):
    """Relative orders r_i and the decoupling matrix rows L_g L_f^{r_i - 1} h_i (SX).

    Raises
    ------
    AnalysisError
        When an output has no finite relative order (L_g L_f^k h_i = 0 for all k < n).
    """
    orders, rows, lam = [], [], []
    for i in range(system.m):
        phi = system.h[i]
        for k in range(1, system.n + 1):
            dphi = ca.jacobian(phi, system.x)
            if not all(_is_zero_pairing(system, dphi, system.g[:, j]) for j in range(system.m)):
                orders.append(k)
                rows.append(ca.mtimes(dphi, system.g))
                break
            phi = lie(phi, system.f, system.x)
        else:
            raise AnalysisError(f"{system.name}: output {system.output_names[i]} has no relative order "
                                f"<= n = {system.n} (it is not affected by the inputs)")
    return orders, ca.vertcat(*rows)


def theorem1(system):
    """Conditions of Theorem 1: dict with r, A (SX), rank_A, S1 (A nonsingular), S2 (sum r = n)."""
    r, a_matrix = relative_orders(system)
    rank, margin = generic_rank(system, a_matrix)
    return {"r": r, "A": a_matrix, "rank_A": rank, "rank_margin": margin,
            "S1": rank == system.m, "S2": sum(r) == system.n}

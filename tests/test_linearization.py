"""Feedback linearization of elastic-joint arms (issue 7): Table 1, the case study, the controller FMU.

Independent references: Table 1 and the section-5 formulas as printed in De Luca (typed here
again, not imported from the module under test); an Euler-Lagrange derivation with CasADi from
kinetic and potential energies written in this file (the .mo files were derived with SymPy);
the closed form of four integrators for the v pulse; the existing reduced / complete two-link
models of De Luca (2000) for the role of the rotor coupling.
"""

from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from cosim.analysis.delta_star import delta_star
from cosim.analysis.lie import AnalysisError, affine_system, theorem1
from cosim.analysis.linearizing import case_study_numbers, linearize, step1
from cosim.analysis.table1 import analyse, main
from cosim.fmus import model_fmu

# Table 1 as printed: type -> (model, r_i, mu_i, dynamic feedback needed, closed-loop integrators)
PRINTED = {
    "single link": ("Table1.SingleLink", (4,), (4,), False, "1 x 4"),
    "cylindric": ("Table1.Cylindric", (4, 4), (4, 4), False, "2 x 4"),
    "polar": ("Table1.Polar", (4, 4), (4, 4), False, "2 x 4"),
    "planar": ("Table1.Planar", (2, 2), (2, 6), True, "2 x 6"),
    "hybrid polar a)": ("Table1.HybridPolar", (3, 2), (4, 2), True, "2 x 4"),
    "hybrid planar b)": ("HybridPlanar", (2, 2), (2, 4), True, "2 x 4"),
    "anthropomorphic": ("Table1.Anthropomorphic", (3, 2, 2), (4, 2, 6), True, "3 x 6"),
}


@pytest.mark.parametrize("robot", list(PRINTED))
def test_table1_row_matches_the_printed_table(robot):
    model, r, mu, dynamic, chains = PRINTED[robot]
    row = analyse("FlexArms.ElasticJoint." + model, robot)
    assert (row.r, row.mu, row.dynamic, row.integrators) == (r, mu, dynamic, chains)
    # D1 holds for every elastic-joint arm (Theorem 5); D2 for these structures (section 4)
    assert row.D1 and row.D2
    assert row.S1 == row.S2 == (not dynamic)


def test_table1_command_prints_every_row(capsys):
    assert main() == 0
    out = capsys.readouterr().out
    for robot, (_, r, mu, dynamic, chains) in PRINTED.items():
        line = next(ln for ln in out.splitlines() if f"  {robot}  " in ln)
        assert ", ".join(map(str, r)) in line and ", ".join(map(str, mu)) in line and chains in line
        assert ("YES" if dynamic else "no") in line and line.rstrip().endswith("yes")


def test_rotor_coupling_is_what_needs_dynamic_feedback():
    # De Luca (2000) two-link planar: reduced model (S = 0) vs complete model (S != 0)
    reduced = affine_system("FlexArms.ElasticJoint.TwoLinkPlanar", outputs="q")
    full = affine_system("FlexArms.ElasticJoint.TwoLinkPlanarFull", outputs="q")
    th_r, th_f = theorem1(reduced), theorem1(full)
    assert th_r["r"] == [4, 4] and th_r["S1"] and th_r["S2"]
    assert th_f["r"] == [2, 2] and not th_f["S1"]
    assert delta_star(full).mu == [2, 6]


def test_case_study_numbers_of_section_5():
    c = case_study_numbers()
    assert c["r"] == [2, 2] and c["rank_A"] == 1 and not c["S1"]
    assert c["mu"] == [2, 4] and c["D1"] and c["D2"]
    assert c["r_bar"] == [4, 4] and c["n_bar"] == 8 == sum(c["r_bar"]) and c["rank_A_bar"] == 2
    # Abar = [[1, 0], [*, 1]] (printed); exact up to round-off of the symbolic solve
    np.testing.assert_allclose(c["A_bar"][:, 0, 0], 1.0, atol=1e-12)
    np.testing.assert_allclose(c["A_bar"][:, 0, 1], 0.0, atol=1e-12)
    np.testing.assert_allclose(c["A_bar"][:, 1, 1], 1.0, atol=1e-12)


def test_decoupling_matrix_and_alpha_against_the_printed_formulas():
    # The printed g41 = A2 / (A3 (A4 - A3 cos^2 x3)) is B_E^-1[1, 1] only when A2 (A1 - JR1 - A2) =
    # A3 A4, i.e. JR0 = JRp = 0 (det B_E = JR1 (A2 (JR0 + (m1 + mp) l1^2) - A3^2 cos^2 q3)); the
    # comparison is made there. With the model's JR0, JRp the printed g41 is ~5 % off (checked too).
    lin = linearize()
    s = lin.system
    pv = s.p_values.copy()
    pv[s.param_names.index("JR0")] = pv[s.param_names.index("JRp")] = 0.0
    p = dict(zip(s.param_names, pv))
    a2, a3 = p["mp"] * p["l2"] ** 2, p["mp"] * p["l1"] * p["l2"]
    a4 = (p["m1"] + p["mp"]) * p["l1"] * p["l2"]
    c3 = np.cos(s.points[:, 2])
    g41 = a2 / (a3 * (a4 - a3 * c3 ** 2))
    g61 = -g41 - c3 / (a4 - a3 * c3 ** 2)
    a_fun = ca.Function("A", [s.x, s.p], [theorem1(s)["A"]])
    a_num = np.array([np.array(a_fun(x, pv)) for x in s.points])
    printed = np.stack([np.stack([g41, -g41], 1), np.stack([g61, -g61], 1)], 1)
    np.testing.assert_allclose(a_num, printed, rtol=1e-12)  # same formula, round-off only
    a_model = s.evaluate(theorem1(s)["A"])
    assert np.all(np.abs(a_model[:, 0, 0] / g41 - 1) > 0.01)  # the printed form needs JR0 = JRp = 0
    alpha, _, _, f_tilde = step1(s)
    np.testing.assert_allclose(s.evaluate(f_tilde[3]).ravel(), 0.0, atol=1e-9)  # f~_4 = 0
    assert not ca.depends_on(alpha[1], s.x) and float(ca.evalf(alpha[1])) == 0.0


def _lagrangian_rhs(T, U, q, dq, tau_e):
    """q'' from Euler-Lagrange with CasADi: M q'' + (d/dq dT/ddq) dq - dT/dq + dU/dq = tau_E."""
    m = ca.hessian(T, dq)[0]
    rest = ca.mtimes(ca.jacobian(ca.gradient(T, dq), q), dq) - ca.gradient(T, q) + ca.gradient(U, q)
    return ca.solve(m, tau_e - rest)


def _energies(name, q, d, P):
    """Kinetic and potential energy of the Table 1 structures (section 2: rotor i on link i-1)."""
    c, s, h = ca.cos, ca.sin, 0.5
    def rod(I, m, dist, phi, dphi, az):  # body at elevation phi, rotating about the vertical at az
        return h * I * ((az * c(phi)) ** 2 + dphi ** 2) + h * m * dist ** 2 * (dphi ** 2 + (c(phi) * az) ** 2)
    el = sum(h * P[f"K{i}"] * (q[2 * i - 1] - q[2 * i - 2] / P[f"NT{i}"]) ** 2
             for i in (1, 2, 3) if f"K{i}" in P and 2 * i <= q.numel() and name != "HybridPolar")
    if name == "SingleLink":
        return h * P["JR1"] * d[0] ** 2 + h * (P["IL"] + P["mL"] * P["dL"] ** 2) * d[1] ** 2, \
            el + P["mL"] * P["g0"] * P["dL"] * s(q[1])
    if name == "Cylindric":
        return (h * P["JR1"] * d[0] ** 2 + h * (P["J1"] + P["JR2p"] + P["J2"] + P["m2"] * q[3] ** 2) * d[1] ** 2
                + h * P["JR2"] * d[2] ** 2 + h * P["m2"] * d[3] ** 2), el
    if name in ("Polar", "HybridPolar"):
        e, de, jr = (q[3], d[3], h * P["JR2"] * d[2] ** 2) if name == "Polar" else (q[2], d[2], h * P["JM2"] * d[2] ** 2)
        if name == "HybridPolar":
            el = h * P["K1"] * (q[1] - q[0] / P["NT1"]) ** 2
        return (h * P["JR1"] * d[0] ** 2 + h * (P["J1"] + P["JR2p"]) * d[1] ** 2 + jr
                + rod(P["I2"], P["m2"], P["d2"], e, de, d[1])), el + P["m2"] * P["g0"] * P["d2"] * s(e)
    if name == "Planar":
        w1, w2 = d[1], d[1] + d[3]
        v2 = P["l1"] ** 2 * w1 ** 2 + P["d2"] ** 2 * w2 ** 2 + 2 * P["l1"] * P["d2"] * c(q[3]) * w1 * w2
        T = (h * P["JR1"] * d[0] ** 2 + h * (P["I1"] + P["m1"] * P["d1"] ** 2 + P["mr2"] * P["l1"] ** 2) * w1 ** 2
             + h * P["JR2"] * (d[1] + d[2]) ** 2 + h * P["I2"] * w2 ** 2 + h * P["m2"] * v2)
        U = P["g0"] * ((P["m1"] * P["d1"] + (P["mr2"] + P["m2"]) * P["l1"]) * s(q[1]) + P["m2"] * P["d2"] * s(q[1] + q[3]))
        return T, el + U
    e2, e3, de2, de3 = q[3], q[3] + q[5], d[3], d[3] + d[5]   # anthropomorphic
    rho = P["l2"] * c(e2) + P["d3"] * c(e3)
    v3 = P["l2"] ** 2 * de2 ** 2 + P["d3"] ** 2 * de3 ** 2 + 2 * P["l2"] * P["d3"] * c(q[5]) * de2 * de3
    T = (h * P["JR1"] * d[0] ** 2 + h * (P["J1"] + P["JR2p"] + P["JR3p"]) * d[1] ** 2 + h * P["JR2"] * d[2] ** 2
         + rod(P["I2"], P["m2"], P["d2"], e2, de2, d[1]) + rod(0, P["mr3"], P["l2"], e2, de2, d[1])
         + h * P["JR3"] * (d[3] + d[4]) ** 2 + h * P["I3"] * ((d[1] * c(e3)) ** 2 + de3 ** 2)
         + h * P["m3"] * (v3 + rho ** 2 * d[1] ** 2))
    U = P["g0"] * ((P["m2"] * P["d2"] + P["mr3"] * P["l2"]) * s(e2) + P["m3"] * (P["l2"] * s(e2) + P["d3"] * s(e3)))
    return T, el + U


@pytest.mark.parametrize("name", ["SingleLink", "Cylindric", "Polar", "Planar", "HybridPolar", "Anthropomorphic"])
def test_table1_models_match_an_independent_lagrangian(name):
    s = affine_system(f"FlexArms.ElasticJoint.Table1.{name}")
    P = dict(zip(s.param_names, s.p_values))
    nq = s.n // 2
    q, d = s.x[:nq], s.x[nq:]
    T, U = _energies(name, q, d, P)
    u = ca.SX.sym("u", s.m)
    motor = {"HybridPolar": [0, 2]}.get(name, list(range(0, nq, 2)))
    tau_e = ca.vertcat(*[u[motor.index(k)] if k in motor else 0 for k in range(nq)])
    ref = ca.Function("ref", [s.x, u], [_lagrangian_rhs(T, U, q, d, tau_e)])
    mod = ca.Function("mod", [s.x, s.p, u], [(s.f + ca.mtimes(s.g, u))[nq:]])
    rng = np.random.default_rng(3)
    for x in s.points:
        uu = rng.normal(size=s.m)
        # both are exact expressions of the same physics: agreement to round-off (1e-9 relative)
        np.testing.assert_allclose(np.array(mod(x, s.p_values, uu)), np.array(ref(x, uu)), rtol=1e-9, atol=1e-9)


BAD = """within Bad;
model NotAffine "x' = -x + u^2"
  input Real u; output Real y; Real x(start = 0);
equation
  der(x) = -x + u^2; y = x;
end NotAffine;
"""
BAD_FIRST_ORDER = """within Bad;
model FirstOrder "x' = -x + u: no (q, dq) pairs"
  input Real u; output Real y; Real x(start = 0);
equation
  der(x) = -x + u; y = x;
end FirstOrder;
"""


@pytest.fixture
def bad_library(tmp_path):
    from cosim.compiler.library import parse_library

    pkg = tmp_path / "Bad"
    pkg.mkdir()
    (pkg / "package.mo").write_text('package Bad "bad inputs"\nend Bad;\n')
    (pkg / "package.order").write_text("NotAffine\nFirstOrder\n")
    (pkg / "NotAffine.mo").write_text(BAD)
    (pkg / "FirstOrder.mo").write_text(BAD_FIRST_ORDER)
    return parse_library(roots=(tmp_path,))


def test_bad_input_models(bad_library):
    with pytest.raises(AnalysisError, match="not affine in the inputs"):
        affine_system("Bad.NotAffine", library=bad_library)
    with pytest.raises(AnalysisError, match="not of elastic-joint"):
        affine_system("Bad.FirstOrder", library=bad_library)
    with pytest.raises(AnalysisError, match="3 outputs .* but 2 inputs"):
        affine_system("FlexArms.ElasticJoint.HybridPlanar", outputs="q")
    with pytest.raises(AnalysisError, match="no output variable 'w'"):
        affine_system("FlexArms.ElasticJoint.HybridPlanar", outputs="w")


def test_controller_file_is_up_to_date():
    from cosim.analysis.controller_mo import CONTROLLER_PATH, controller_source

    from cosim.generated_text import numeric_mismatches

    problems = numeric_mismatches(Path(CONTROLLER_PATH).read_text(), controller_source())
    assert not problems, f"regenerate with: python -m cosim.analysis.controller_mo ({problems[:3]})"


# ---- the controller FMU in the co-simulation ------------------------------------------------

CONTROLLER = "FlexArms.Control.HybridPlanarLinearizing"


@pytest.fixture(scope="module")
def hybrid(scenario_runs):
    """The session's run of hybrid_linearizing: (results folder, read only; metrics)."""
    metrics, folder = scenario_runs.get("hybrid_linearizing")
    return folder, metrics


def test_controller_fmu_passes_fmpy_validation():
    from fmpy.validation import validate_fmu

    assert validate_fmu(str(model_fmu(CONTROLLER))) == []


def test_exact_model_tracks_both_outputs_below_1e_6(hybrid):
    from cosim.traces.io import read_csv

    folder, metrics = hybrid
    assert metrics["complete"] and metrics["max_tracking_error"] < 1e-6
    d = read_csv(folder / "result.csv")
    assert abs(d["reference.y_d[1]"][-1] - 0.8) < 1e-12 and abs(d["reference.y_d[2]"][-1] + 0.5) < 1e-12


def test_model_mismatch_is_seen(tmp_path):
    # 5 % stiffer joint in the plant only: the linearization is no longer exact -> errors far above 1e-6
    from cosim.runner import run_scenario

    m = run_scenario("hybrid_linearizing", results=tmp_path,
                     overrides={"variants": {}, "components.plant.parameters": {"K": 21.0}})
    assert m["complete"] and m["max_tracking_error"] > 1e-5


def test_step_on_y1_alone_leaves_y2_within_1e_6(hybrid):
    from cosim.reports.hybrid import decoupling

    folder, _ = hybrid
    y2_max, y1_end = decoupling(folder / "step_y1")
    assert y2_max < 1e-6 and abs(y1_end - 0.8) < 1e-6


def test_v_pulse_gives_four_integrators(hybrid):
    from cosim.reports.hybrid import pulse_errors
    from cosim.scenario import load_scenario

    folder, _ = hybrid
    planner = load_scenario("hybrid_linearizing").variant("v_pulse")["planner"]
    err1, y2_max, peak = pulse_errors(folder / "v_pulse", planner)
    # closed form a ((t - t0)_+^4 - (t - t1)_+^4) / 24 = 4.53e-3 rad at 0.6 s. Measured 8e-11:
    # the midpoint hold residue is O(h^2); 1e-8 (2e-6 of the peak) leaves 100x margin and would
    # catch any wrong chain length or gain (a chain of 3 or 5 integrators is off by > 1e-3 rad)
    assert abs(peak - 2.0 * (0.5 ** 4 - 0.3 ** 4) / 24) < 1e-12
    assert err1 < 1e-8 and y2_max < 1e-7


def test_comparison_with_motor_pd_and_feedforward(hybrid, capsys):
    from cosim.reports.hybrid import comparison_table
    from cosim.traces.io import read_csv

    folder, metrics = hybrid
    pd = metrics["variants"]["motor_pd"]
    with capsys.disabled():
        print("\n" + comparison_table(metrics))
    assert pd["complete"] and pd["max_tracking_error"] < 1e-6  # exact feedforward, hold-aware
    # same arm, same task: both deliver the torque of the (independently written) inverse model
    tau_d = read_csv(folder / "feedforward.csv")["tau_d[1]"]
    for m in (metrics, pd):
        assert abs(m["peak_torque"] - np.max(np.abs(tau_d))) < 1e-3 * np.max(np.abs(tau_d))


def test_singular_point_stops_the_master_cleanly(hybrid, tmp_path):
    # det Q > 3.2e4 for every physical state of this arm (it depends on q3 only: 47203 at q3 = 0,
    # 42225 at |q3| = 0.52); requiring |det Q| >= 45000 makes the path of the task cross a
    # "singular" point (q3 ~ -0.3 rad) mid-run: the FMU returns fmi2Error, the run stops.
    from cosim.runner import run_scenario
    from cosim.traces.io import read_csv

    folder, _ = hybrid
    m = run_scenario("hybrid_linearizing", results=tmp_path,
                     overrides={"variants": {}, "components.controller.parameters.detQ_min": 45000.0})
    assert m["complete"] is False and "controller" in m["error"]
    base = read_csv(folder / "result.csv")
    t_cross = base["time"][np.argmax(np.abs(base["controller.det_Q"]) < 45000.0)]
    stopped = read_csv(tmp_path / "hybrid_linearizing" / "result.csv")["time"][-1]
    assert 0.05 < t_cross and abs(stopped - t_cross) <= 2e-4  # stops at the sample where it is reached


@pytest.mark.parametrize("name", ["SingleLink", "Cylindric", "Polar", "Planar", "HybridPolar", "Anthropomorphic"])
def test_table1_models_compile_and_validate(name):
    from fmpy.validation import validate_fmu

    assert validate_fmu(str(model_fmu(f"FlexArms.ElasticJoint.Table1.{name}"))) == []


@pytest.mark.parametrize("name", ["SingleLink", "Cylindric", "Polar", "Planar", "HybridPolar", "Anthropomorphic"])
def test_table1_fmus_conserve_energy(name):
    # undamped, unforced: T + U (written in this file) constant along the FMU's own solution
    from fmpy import simulate_fmu

    s = affine_system(f"FlexArms.ElasticJoint.Table1.{name}")
    nq = s.n // 2
    P = dict(zip(s.param_names, s.p_values))
    starts = {f"dq[{i + 1}]": 0.5 + 0.3 * i for i in range(nq)}
    r = simulate_fmu(str(model_fmu(f"FlexArms.ElasticJoint.Table1.{name}")), fmi_type="ModelExchange",
                     stop_time=1.0, output_interval=1e-2, relative_tolerance=1e-12, start_values=starts,
                     output=s.state_names)
    T, U = _energies(name, s.x[:nq], s.x[nq:], P)
    energy = ca.Function("E", [s.x], [T + U]).map(len(r))
    e = np.array(energy(np.array([r[n] for n in s.state_names]))).ravel()
    # 1e-6 relative: the integrator runs at rtol 1e-12 (drift ~1e-10); an inconsistent B_E / c_E pair
    # does no longer conserve T + U at all (first-order drift)
    assert abs(e[0]) > 1e-3 and np.max(np.abs(e - e[0])) / abs(e[0]) < 1e-6

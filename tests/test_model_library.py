"""The arm library (issue 3): each FMU against an independent scipy copy of its equations, energy
conservation of the undamped models, free-oscillation frequencies, and the generated examples."""

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from scipy.linalg import eigh

from cosim.beam import beam_modes, fit_deluca
import cosim.beam.modelica_data as modelica_data
from cosim.beam.modelica_data import ARMS, EXAMPLES_DIR, stale_examples

from reference_ode import input_table, zoh_reference

T_RUN, H = 2.0, 1e-3
EXPECTED = ["FlexArms.ElasticJoint.OneLink", "FlexArms.ElasticJoint.TwoLinkPlanar",
            "FlexArms.ElasticJoint.TwoLinkPlanarFull", "FlexArms.ElasticJoint.HybridPlanar",
            "FlexArms.FlexibleLink.OneLinkModal", "FlexArms.FlexibleLink.OneLinkAssumedModes",
            "FlexArms.FlexibleLink.TwoLinkFlexForearm", "FlexArms.Control.MotorPD",
            "FlexArms.Examples.DeLucaOneLink", "FlexArms.Examples.KwonBookArm", "FlexArms.Examples.KwonBookArm2"]


def _params(path):
    """Independent parameters of an FMU (start values), as floats; arrays as numpy arrays."""
    md = read_model_description(str(path))
    out = {}
    for v in md.modelVariables:
        if v.causality == "parameter":
            base, _, idx = v.name.partition("[")
            if not idx:
                out[base] = float(v.start)
            else:
                out.setdefault(base, {})[tuple(int(i) for i in idx.rstrip("]").split(","))] = float(v.start)
    for key, val in out.items():
        if isinstance(val, dict):
            shape = tuple(max(k[d] for k in val) for d in range(len(next(iter(val)))))
            arr = np.zeros(shape)
            for k, x in val.items():
                arr[tuple(i - 1 for i in k)] = x
            out[key] = arr
    return out


# ---- independent right-hand sides --------------------------------------------------------


def two_link_terms(p, q, dq):
    a1 = p["I1"] + p["m1"] * p["d1"] ** 2 + p["I2"] + p["m2"] * (p["l1"] ** 2 + p["d2"] ** 2) + p["mm2"] * p["l1"] ** 2
    a1 += p.get("Jr2", 0.0)
    a2, a3 = p["m2"] * p["l1"] * p["d2"], p["I2"] + p["m2"] * p["d2"] ** 2
    c2, s2 = np.cos(q[1]), np.sin(q[1])
    M = np.array([[a1 + 2 * a2 * c2, a3 + a2 * c2], [a3 + a2 * c2, a3]])
    c = np.array([-a2 * s2 * (2 * dq[0] * dq[1] + dq[1] ** 2), a2 * s2 * dq[0] ** 2])
    k1 = p["m1"] * p["d1"] + (p["m2"] + p["mm2"]) * p["l1"]
    g = p["g0"] * np.array([k1 * np.cos(q[0]) + p["m2"] * p["d2"] * np.cos(q[0] + q[1]),
                            p["m2"] * p["d2"] * np.cos(q[0] + q[1])])
    return M, c, g


def two_link_rhs(p, full=False):
    S = np.array([[0, p["J"][1] / p["NT2"]], [0, 0]]) if full else np.zeros((2, 2))
    if full:
        p = dict(p, Jr2=p["J"][1] / p["NT2"] ** 2)
    K, D, J = np.diag(p["K"]), np.diag(p["D"]), np.diag(p["J"])

    def rhs(t, x, tau):
        q, th, dq, dth = x[0:2], x[2:4], x[4:6], x[6:8]
        M, c, g = two_link_terms(p, q, dq)
        big = np.block([[M, S], [S.T, J]])
        f = np.concatenate([-(c + g + K @ (q - th) + D @ (dq - dth)), tau - K @ (th - q) - D @ (dth - dq)])
        acc = np.linalg.solve(big, f)
        return np.concatenate([dq, dth, acc])
    return rhs


def hybrid_rhs(p):
    A1 = p["JR0"] + p["JR1"] + p["JRp"] + p["m1"] * p["l1"] ** 2 + p["mp"] * (p["l1"] ** 2 + p["l2"] ** 2)
    A2, A3 = p["JRp"] + p["mp"] * p["l2"] ** 2, p["mp"] * p["l1"] * p["l2"]
    K, NT, JR1 = p["K"], p["NT"], p["JR1"]

    def rhs(t, x, tau):
        q, dq = x[:3], x[3:]
        c3, s3 = np.cos(q[2]), np.sin(q[2])
        B = np.array([[A1 + 2 * A3 * c3, JR1, A2 + A3 * c3], [JR1, JR1, 0], [A2 + A3 * c3, 0, A2]])
        e = K * (q[2] - q[1] / NT)
        eta = np.array([-A3 * s3 * (2 * dq[0] * dq[2] + dq[2] ** 2), -e / NT, A3 * s3 * dq[0] ** 2 + e])
        return np.concatenate([dq, np.linalg.solve(B, np.array([tau[0], tau[1], 0.0]) - eta)])
    return rhs


def friction(p, w):
    return p["Fc"] * np.tanh(w / p["v_eps"]) + p["Bv"] * w


def modal_rhs(p):
    n = int(p["n"]) if "n" in p else len(np.atleast_1d(p["omega"]))
    om, dphi0, zeta = (np.atleast_1d(p[k]) for k in ("omega", "dphi0", "zeta"))

    def rhs(t, x, tau):
        th, d, dth, dd = x[0], x[1:1 + n], x[1 + n], x[2 + n:]
        u = tau[0] - friction(p, dth + dphi0 @ dd)
        return np.concatenate([[dth], dd, [u / p["J0"]], dphi0 * u - 2 * zeta * om * dd - om ** 2 * d])
    return rhs


def assumed_rhs(p):
    M, D, K, B, Cj = (np.atleast_2d(p[k]) if k in "MDK" else np.atleast_1d(p[k]) for k in ("M", "D", "K", "B", "C_joint"))

    def rhs(t, x, tau):
        m = len(B)
        q, dq = x[:m], x[m:]
        u = tau[0] - friction(p, Cj @ dq)
        return np.concatenate([dq, np.linalg.solve(M, B * u - D @ dq - K @ q)])
    return rhs


def forearm_matrices(p, x):
    th2, d, dth, dd = x[1], x[2:4], x[4:6], x[6:8]
    h1, h2, h3, J1, J2 = (p[k] for k in ("h1", "h2", "h3", "J1", "J2"))
    c2, s2 = np.cos(th2), np.sin(th2)
    Hs, dHs = h1 * d[0] + h2 * d[1], h1 * dd[0] + h2 * dd[1]
    M = np.array([[J1 + J2 + 2 * h3 * c2 - 2 * Hs * s2, J2 + h3 * c2 - Hs * s2, h1 * c2, h2 * c2],
                  [J2 + h3 * c2 - Hs * s2, J2, 0, 0], [h1 * c2, 0, 1, 0], [h2 * c2, 0, 0, 1]])
    w = h3 * s2 + Hs * c2
    c = np.array([-(2 * dth[0] * dth[1] + dth[1] ** 2) * w - 2 * (dth[0] + dth[1]) * dHs * s2,
                  dth[0] ** 2 * w, dth[0] ** 2 * h1 * s2, dth[0] ** 2 * h2 * s2])
    return M, c


def forearm_rhs(p):
    om, zeta, dphi0 = p["omega"], p["zeta"], p["dphi0"]

    def rhs(t, x, tau):
        M, c = forearm_matrices(p, x)
        dd = x[6:8]
        f = np.array([tau[0], tau[1], dphi0[0] * tau[1], dphi0[1] * tau[1]]) - c
        f[2:] -= 2 * zeta * om * dd + om ** 2 * x[2:4]
        return np.concatenate([x[4:], np.linalg.solve(M, f)])
    return rhs


def one_link_rhs_p(p):
    def rhs(t, s, tau):
        q, th, dq, dth = s
        ddq = (-p["m"] * p["g0"] * p["d"] * np.sin(q) - p["K"] * (q - th) - p["D"] * (dq - dth)) / p["M"]
        return [dq, dth, ddq, (tau[0] - p["K"] * (th - q) - p["D"] * (dth - dq)) / p["J"]]
    return rhs


def _torque2(t):
    t = np.asarray(t, float)
    return np.vstack([2.0 * np.sin(2 * np.pi * 0.7 * t) + 3.0 * (t > 0.5), 0.8 * np.cos(2 * np.pi * 1.1 * t) - 1.0 * (t > 1.2)])


def _torque1(t):
    t = np.asarray(t, float)
    return np.atleast_2d(0.3 * np.sin(2 * np.pi * 0.9 * t) + 0.2 * (t > 0.4) - 0.35 * (t > 1.1))


FRICTION = {"Fc": 0.02, "Bv": 0.01, "v_eps": 0.01}
# name: (rhs factory, inputs, outputs compared, state names in rhs order, start overrides, torque)
CASES = {
    "FlexArms.ElasticJoint.OneLink": (one_link_rhs_p, ["tau"], ["q", "theta"], ["q", "theta", "dq", "dtheta"], {"D": 0.1}, _torque1),
    "FlexArms.ElasticJoint.TwoLinkPlanar": (two_link_rhs, ["tau[1]", "tau[2]"], ["q[1]", "q[2]", "theta[1]"],
                                            ["q[1]", "q[2]", "theta[1]", "theta[2]", "dq[1]", "dq[2]", "dtheta[1]", "dtheta[2]"],
                                            {"D[1]": 0.5, "D[2]": 0.2}, lambda t: _torque2(t) * 6 + 15),
    "FlexArms.ElasticJoint.TwoLinkPlanarFull": (lambda p: two_link_rhs(p, full=True), ["tau[1]", "tau[2]"], ["q[1]", "q[2]", "theta[2]"],
                                                ["q[1]", "q[2]", "theta[1]", "theta[2]", "dq[1]", "dq[2]", "dtheta[1]", "dtheta[2]"],
                                                {}, lambda t: _torque2(t) * 6 + 15),
    "FlexArms.ElasticJoint.HybridPlanar": (hybrid_rhs, ["tau[1]", "tau[2]"], ["q[1]", "q[2]", "q[3]"],
                                           ["q[1]", "q[2]", "q[3]", "dq[1]", "dq[2]", "dq[3]"], {}, lambda t: 0.1 * _torque2(t)),
    "FlexArms.Examples.DeLucaOneLink": (modal_rhs, ["tau"], ["theta", "delta[1]", "delta[3]", "y_tip"],
                                        ["theta", "delta[1]", "delta[2]", "delta[3]", "dtheta", "ddelta[1]", "ddelta[2]", "ddelta[3]"],
                                        dict(FRICTION, **{"zeta[1]": 0.02, "zeta[2]": 0.01, "zeta[3]": 0.0}), _torque1),
    "FlexArms.Examples.KwonBookArm": (assumed_rhs, ["tau"], ["q[1]", "q[2]", "q[5]", "theta_joint", "strain_base"],
                                      [f"q[{i}]" for i in range(1, 6)] + [f"dq[{i}]" for i in range(1, 6)], FRICTION, _torque1),
    "FlexArms.FlexibleLink.TwoLinkFlexForearm": (forearm_rhs, ["tau[1]", "tau[2]"], ["theta[1]", "theta[2]", "delta[1]", "delta[2]", "y_tip"],
                                                 ["theta[1]", "theta[2]", "delta[1]", "delta[2]", "dtheta[1]", "dtheta[2]", "ddelta[1]", "ddelta[2]"],
                                                 {}, lambda t: 0.2 * _torque2(t)),
}


def test_library_has_every_model(library_fmus):
    assert set(EXPECTED) <= set(library_fmus)


def test_examples_are_what_the_beam_solver_writes():
    stale = stale_examples()
    assert not stale, f"stale examples (run `cosim beam-data`): {stale}"


def _perturbed_solver(monkeypatch, relative):
    """Make the beam solver's modal data come out ``1 + relative`` times larger."""
    exact = modelica_data.modelica_parameters

    def perturbed(*args, **kwargs):
        params = exact(*args, **kwargs)
        return {k: v if k == "n" else np.asarray(v, dtype=float) * (1 + relative) for k, v in params.items()}

    monkeypatch.setattr(modelica_data, "modelica_parameters", perturbed)


@pytest.mark.parametrize("relative", [1e-13, -1e-13, 1e-12, -1e-12])
def test_example_check_ignores_machine_noise(monkeypatch, relative):
    # 1e-13 relative is 25x what other machines' libm and BLAS were seen to move (4e-15); 1e-12
    # flips the 12th digit of some numbers, so the text differs, and the check still passes.
    texts = {name: modelica_data.example_source(name) for name in ARMS}
    _perturbed_solver(monkeypatch, relative)
    assert stale_examples() == {}
    if abs(relative) == 1e-12:
        assert any(modelica_data.example_source(name) != texts[name] for name in ARMS)


def test_example_check_finds_a_changed_solution(monkeypatch, tmp_path):
    _perturbed_solver(monkeypatch, 1e-6)
    stale = stale_examples()
    assert set(stale) == {f"{name}.mo" for name in ARMS}
    assert all(reason.startswith("line ") and "!=" in reason for reason in stale["DeLucaOneLink.mo"])
    assert stale_examples(tmp_path) == {f"{name}.mo": ["missing"] for name in ARMS}


def test_deluca_tip_angle_is_eq_8_of_the_beam_solver(library_fmus):
    """y_tip of the FMU = theta + sum phi_j(l) / l delta_j (De Luca 2000, eq. 8), the gains
    phi_j(l) / l evaluated here from the beam solver's mode shapes (not the model's phiL), on a
    forced run. The generated file holds 12 digits, so 1e-10 of the deflection term; the bug
    of phiL = phi_j(l) (no division by l) left 0.3 of it."""
    modes = beam_modes(fit_deluca().beam, n_modes=3, boundary="hub")
    gain = modes.phi(np.array([modes.beam.length]))[:, 0] / modes.beam.length
    delta = [f"delta[{j}]" for j in (1, 2, 3)]
    res = simulate_fmu(str(library_fmus["FlexArms.Examples.DeLucaOneLink"]), fmi_type="CoSimulation",
                       stop_time=0.5, step_size=H, output_interval=H, input=input_table(_torque1, H, 0.5, ["tau"]),
                       output=["theta", "y_tip"] + delta)
    deflection = np.stack([res[d] for d in delta], axis=1) @ gain
    err = np.max(np.abs(res["y_tip"] - res["theta"] - deflection))
    print(f"DeLucaOneLink: phi_j(l)/l = {gain}; max |y_tip - eq. 8| = {err:.1e} "
          f"(deflection term peak {np.max(np.abs(deflection)):.1e} rad)")
    assert np.max(np.abs(deflection)) > 1e-4 and err <= 1e-10 * np.max(np.abs(deflection))


def test_forearm_tip_gains_are_the_fits(library_fmus):
    """TwoLinkFlexForearm's hand-typed phiL = phi_i(l2) / l2 of fit_deluca's hub modes, signs
    matched to its dphi0, to the 6 digits the model prints (half a unit of the last: 5e-6)."""
    p = _params(library_fmus["FlexArms.FlexibleLink.TwoLinkFlexForearm"])
    modes = beam_modes(fit_deluca().beam, n_modes=2, boundary="hub")
    assert p["l2"] == modes.beam.length
    gain = np.sign(p["dphi0"] * modes.dphi0) * modes.phi(np.array([p["l2"]]))[:, 0] / p["l2"]
    print(f"TwoLinkFlexForearm phiL = {p['phiL']}, fit {gain}")
    np.testing.assert_allclose(p["phiL"], gain, rtol=0, atol=5e-6 + 1e-12)


def _outputs_from_states(name, p, x):
    """Compared outputs that are not states, from the reference states."""
    if name == "FlexArms.Examples.DeLucaOneLink":
        return {"y_tip": x[:, 0] + x[:, 1:4] @ p["phiL"]}
    if name == "FlexArms.Examples.KwonBookArm":
        return {"theta_joint": x[:, :5] @ p["C_joint"], "strain_base": x[:, :5] @ p["C_strain_base"]}
    if name == "FlexArms.FlexibleLink.TwoLinkFlexForearm":
        return {"y_tip": x[:, 1] + x[:, 2:4] @ p["phiL"]}
    return {}


@pytest.mark.parametrize("name", sorted(CASES))
def test_fmu_matches_independent_scipy_model(library_fmus, name):
    make_rhs, inputs, compared, states, overrides, torque = CASES[name]
    path = library_fmus[name]
    p = _params(path)
    for key, value in overrides.items():
        base, _, idx = key.partition("[")
        if idx:
            p[base] = np.array(p[base], dtype=float)
            p[base][int(idx.rstrip("]")) - 1] = value
        else:
            p[base] = value
    res = simulate_fmu(str(path), fmi_type="CoSimulation", stop_time=T_RUN, step_size=H, output_interval=H,
                       input=input_table(torque, H, T_RUN, inputs), start_values=overrides,
                       output=sorted(set(compared + states)))
    x0 = [res[s][0] for s in states]
    t, x = zoh_reference(lambda s, y, u: make_rhs(p)(s, y, np.atleast_1d(u)),
                         x0, lambda tt: torque(tt).T if np.ndim(tt) else torque(tt), H, T_RUN)
    extra = _outputs_from_states(name, p, x)
    for out in compared:
        ref = extra[out] if out in extra else x[:, states.index(out)]
        err = np.max(np.abs(res[out] - ref))
        scale = np.max(np.abs(ref))
        print(f"{name}: max |{out} error| = {err:.2e} (signal peak {scale:.2e})")
        assert scale > 1e-6 and err <= 1e-6


# ---- energy -------------------------------------------------------------------------------


def _energy(name, p, r):
    """Total energy along a run (kinetic + elastic + gravity), typed independently of the models."""
    col = lambda *names: np.stack([r[n] for n in names], axis=1)
    if name == "FlexArms.ElasticJoint.OneLink":
        return (0.5 * p["M"] * r["dq"] ** 2 + 0.5 * p["J"] * r["dtheta"] ** 2 + 0.5 * p["K"] * (r["q"] - r["theta"]) ** 2
                - p["m"] * p["g0"] * p["d"] * np.cos(r["q"]))
    if name.startswith("FlexArms.ElasticJoint.TwoLinkPlanar"):
        full = name.endswith("Full")
        pp = dict(p, Jr2=p["J"][1] / p["NT2"] ** 2) if full else p
        q, dq, th, dth = col("q[1]", "q[2]"), col("dq[1]", "dq[2]"), col("theta[1]", "theta[2]"), col("dtheta[1]", "dtheta[2]")
        e = []
        for k in range(len(r)):
            M, _, _ = two_link_terms(pp, q[k], dq[k])
            kin = 0.5 * dq[k] @ M @ dq[k] + 0.5 * dth[k] @ np.diag(p["J"]) @ dth[k]
            if full:
                kin += dq[k][0] * p["J"][1] / p["NT2"] * dth[k][1]
            k1 = p["m1"] * p["d1"] + (p["m2"] + p["mm2"]) * p["l1"]
            grav = p["g0"] * (k1 * np.sin(q[k][0]) + p["m2"] * p["d2"] * np.sin(q[k][0] + q[k][1]))
            e.append(kin + 0.5 * (q[k] - th[k]) @ np.diag(p["K"]) @ (q[k] - th[k]) + grav)
        return np.array(e)
    if name == "FlexArms.ElasticJoint.HybridPlanar":
        A1 = p["JR0"] + p["JR1"] + p["JRp"] + p["m1"] * p["l1"] ** 2 + p["mp"] * (p["l1"] ** 2 + p["l2"] ** 2)
        A2, A3 = p["JRp"] + p["mp"] * p["l2"] ** 2, p["mp"] * p["l1"] * p["l2"]
        q, dq = col("q[1]", "q[2]", "q[3]"), col("dq[1]", "dq[2]", "dq[3]")
        e = []
        for k in range(len(r)):
            c3 = np.cos(q[k][2])
            B = np.array([[A1 + 2 * A3 * c3, p["JR1"], A2 + A3 * c3], [p["JR1"], p["JR1"], 0], [A2 + A3 * c3, 0, A2]])
            e.append(0.5 * dq[k] @ B @ dq[k] + 0.5 * p["K"] * (q[k][2] - q[k][1] / p["NT"]) ** 2)
        return np.array(e)
    if name == "FlexArms.Examples.DeLucaOneLink":
        d, dd = col("delta[1]", "delta[2]", "delta[3]"), col("ddelta[1]", "ddelta[2]", "ddelta[3]")
        return 0.5 * p["J0"] * r["dtheta"] ** 2 + 0.5 * np.sum(dd ** 2 + (p["omega"] * d) ** 2, axis=1)
    if name == "FlexArms.Examples.KwonBookArm":
        q, dq = col(*[f"q[{i}]" for i in range(1, 6)]), col(*[f"dq[{i}]" for i in range(1, 6)])
        return 0.5 * np.einsum("ki,ij,kj->k", dq, p["M"], dq) + 0.5 * np.einsum("ki,ij,kj->k", q, p["K"], q)
    if name == "FlexArms.FlexibleLink.TwoLinkFlexForearm":
        x = col("theta[1]", "theta[2]", "delta[1]", "delta[2]", "dtheta[1]", "dtheta[2]", "ddelta[1]", "ddelta[2]")
        e = []
        for k in range(len(r)):
            M, _ = forearm_matrices(p, x[k])
            e.append(0.5 * x[k][4:] @ M @ x[k][4:] + 0.5 * np.sum((p["omega"] * x[k][2:4]) ** 2))
        return np.array(e)
    raise KeyError(name)


ENERGY_STARTS = {
    "FlexArms.ElasticJoint.OneLink": {"dq": 2.0, "q": 0.3},
    "FlexArms.ElasticJoint.TwoLinkPlanar": {"dq[1]": 3.0, "dq[2]": -2.0, "q_start[2]": 0.5},
    "FlexArms.ElasticJoint.TwoLinkPlanarFull": {"dq[1]": 3.0, "dq[2]": -2.0, "dtheta[2]": 1.0},
    "FlexArms.ElasticJoint.HybridPlanar": {"dq[1]": 2.0, "dq[3]": -1.0, "q[3]": 0.4},
    "FlexArms.Examples.DeLucaOneLink": {"dtheta": 1.0, "delta_start[1]": 0.01, "delta_start[2]": -0.003},
    "FlexArms.Examples.KwonBookArm": {"dq[1]": 1.0, "q_start[2]": 0.002, "q_start[3]": -0.001},
    "FlexArms.FlexibleLink.TwoLinkFlexForearm": {"dtheta[1]": 1.5, "dtheta[2]": -1.0, "delta[1]": 0.01,
                                                 "zeta[1]": 0.0, "zeta[2]": 0.0},
}


@pytest.mark.parametrize("name", sorted(ENERGY_STARTS))
def test_undamped_models_conserve_energy(library_fmus, name):
    path = library_fmus[name]
    p = _params(path)
    p.update({k: v for k, v in ENERGY_STARTS[name].items() if "[" not in k and k in p})
    for key, value in ENERGY_STARTS[name].items():
        base, _, idx = key.partition("[")
        if idx and base in p and isinstance(p[base], np.ndarray):
            p[base][int(idx.rstrip("]")) - 1] = value
    md = read_model_description(str(path))
    states = [v.derivative.name for v in md.modelVariables if v.derivative is not None]
    r = simulate_fmu(str(path), fmi_type="ModelExchange", stop_time=5.0, output_interval=5e-3,
                     relative_tolerance=1e-12, start_values=ENERGY_STARTS[name], output=states)
    e = _energy(name, p, r)
    drift = np.max(np.abs(e - e[0])) / abs(e[0])
    print(f"{name}: energy {e[0]:.6g} J, max relative drift over 5 s {drift:.2e}")
    assert abs(e[0]) > 1e-3 and drift <= 1e-6


# ---- free oscillation ---------------------------------------------------------------------


def _peak_frequencies(signal, dt, guesses):
    """Frequencies of the spectral peaks nearest each guess (Hann window, zero padding,
    parabolic interpolation of the log magnitude)."""
    n = len(signal)
    spec = np.abs(np.fft.rfft((signal - signal.mean()) * np.hanning(n), 16 * n))
    freqs = np.fft.rfftfreq(16 * n, dt)
    found = []
    for f0 in guesses:
        band = np.flatnonzero((freqs > 0.9 * f0) & (freqs < 1.1 * f0))
        k = band[np.argmax(spec[band])]
        a, b, c = np.log(spec[k - 1:k + 2])
        found.append(freqs[k] + 0.5 * (a - c) / (a - 2 * b + c) * (freqs[1] - freqs[0]))
    return np.array(found)


def _model_frequencies(name, p):
    """Eigenfrequencies (Hz) of the model's own linearization at rest."""
    if name in ("FlexArms.Examples.DeLucaOneLink", "FlexArms.FlexibleLink.OneLinkModal"):
        return np.atleast_1d(p["omega"]) / (2 * np.pi)
    if name in ("FlexArms.Examples.KwonBookArm", "FlexArms.Examples.KwonBookArm2", "FlexArms.FlexibleLink.OneLinkAssumedModes"):
        M, K = np.atleast_2d(p["M"]), np.atleast_2d(p["K"])
    else:  # forearm, linearized at theta2 = 0, delta = 0
        M, _ = forearm_matrices(p, np.zeros(8))
        K = np.diag([0, 0, *(p["omega"] ** 2)])
    w2 = eigh(K, M, eigvals_only=True)
    return np.sqrt(w2[w2 > 1e-9]) / (2 * np.pi)


FREE = {
    "FlexArms.Examples.DeLucaOneLink": ({"delta_start[1]": 1e-3, "delta_start[2]": 1e-3, "delta_start[3]": 1e-3}, "delta[{}]", [1, 2, 3]),
    "FlexArms.FlexibleLink.OneLinkModal": ({"delta_start[1]": 1e-3}, "delta[{}]", [1]),
    "FlexArms.Examples.KwonBookArm": ({f"q_start[{i}]": 1e-4 for i in range(2, 6)}, "q[{}]", [2, 3, 4, 5]),
    "FlexArms.Examples.KwonBookArm2": ({"q_start[2]": 1e-4, "q_start[3]": 1e-4}, "q[{}]", [2, 3]),
    "FlexArms.FlexibleLink.OneLinkAssumedModes": ({"q_start[2]": 1e-3}, "q[{}]", [2]),
    "FlexArms.FlexibleLink.TwoLinkFlexForearm": ({"delta[1]": 1e-4, "delta[2]": 1e-4, "zeta[1]": 0.0, "zeta[2]": 0.0}, "delta[{}]", [1, 2]),
}


@pytest.mark.parametrize("name", sorted(FREE))
def test_free_oscillation_at_model_eigenfrequencies(library_fmus, name):
    starts, pattern, indices = FREE[name]
    path = library_fmus[name]
    p = _params(path)
    expected = _model_frequencies(name, p)
    dt = 1e-3
    outs = [pattern.format(i) for i in indices]
    r = simulate_fmu(str(path), fmi_type="CoSimulation", stop_time=20.0, step_size=dt, output_interval=dt,
                     start_values=starts, output=outs)
    signal = np.sum([r[o] / np.max(np.abs(r[o])) for o in outs], axis=0)
    found = _peak_frequencies(signal, dt, expected)
    print(f"{name}: model {np.round(expected, 4)} Hz, FFT {np.round(found, 4)} Hz")
    np.testing.assert_allclose(found, expected, rtol=5e-3)


def test_deluca_frequencies_are_the_beam_solvers():
    beam_hz = fit_deluca().achieved[:3]
    p_hz = np.array([4.7175, 14.3949, 26.9193])
    np.testing.assert_allclose(beam_hz, p_hz, atol=1e-4)
    text = (EXAMPLES_DIR / "DeLucaOneLink.mo").read_text()
    omega = [float(v) for v in text.split("omega = {")[1].split("}")[0].split(",")]
    np.testing.assert_allclose(np.array(omega) / (2 * np.pi), p_hz, atol=1e-4)

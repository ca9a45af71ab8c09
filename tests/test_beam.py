"""Tests of cosim.beam: frequency equation limits, orthonormality, frames, parameter fits."""

import json
import math

import numpy as np
import pytest
from scipy.integrate import quad

from cosim.beam import (Beam, beam_modes, clamped_frame, fit_deluca, fit_kwon_book,
                        fit_kwon_book_hub, frequency_roots, kwon_book_frame, modal_model,
                        model_frequencies, modelica_parameters, pinned_frame)

# A De Luca-like arm with every boundary term active (hub, tip mass, tip inertia).
ARM = Beam(length=0.7, density=2.0825, stiffness=2.567, hub_inertia=6.2e-4, tip_mass=0.131,
           tip_inertia=7.6e-4)


def test_pinned_free_limit():
    # Hub inertia 0 and no tip body: pinned-free roots (handbook values, 4 decimals, so the
    # rounding error is <= 5e-5; 1e-4 is the brief's tolerance).
    beam = Beam(length=0.7, density=2.0, stiffness=3.0)
    roots = frequency_roots(beam, n_modes=4, boundary="hub")
    np.testing.assert_allclose(roots, [3.9266, 7.0686, 10.2102, 13.3518], rtol=0, atol=1e-4)


@pytest.mark.parametrize("boundary", ["hub", "clamped"])
def test_clamped_free_limit(boundary):
    # J_h = 1e12 rho l^3: the hub cannot turn, clamped-free roots (handbook, 4 decimals, 1e-4).
    beam = Beam(length=0.7, density=2.0, stiffness=3.0, hub_inertia=1e12 * 2.0 * 0.7**3)
    roots = frequency_roots(beam, n_modes=4, boundary=boundary)
    np.testing.assert_allclose(roots, [1.8751, 4.6941, 7.8548, 10.9955], rtol=0, atol=1e-4)


def test_pinned_pinned_limit():
    # No rotary inertias: pinned-pinned roots are exactly i pi; brentq converges to ~1e-14,
    # so 1e-10 leaves four orders of margin and still catches any wrong row.
    beam = Beam(length=1.3, density=1.0, stiffness=1.0, tip_mass=5.0)  # m_t cannot move
    roots = frequency_roots(beam, n_modes=4, boundary="pinned_pinned")
    np.testing.assert_allclose(roots, np.pi * np.arange(1, 5), rtol=1e-10)


def _inner(beam, f, g, *, hub=True):
    """Generalized mass product of two shape functions f(x, k), g(x, k) by scipy quad."""
    l = beam.length
    beam_part = quad(lambda x: beam.density * f(x, 0) * g(x, 0), 0, l, epsabs=1e-14,
                     epsrel=1e-13, limit=200)[0]
    value = beam_part + beam.tip_mass * f(l, 0) * g(l, 0) + beam.tip_inertia * f(l, 1) * g(l, 1)
    return value + (beam.hub_inertia * f(0.0, 1) * g(0.0, 1) if hub else 0.0)


def _shape_functions(modes, *, with_rigid):
    funcs = [lambda x, k, i=i: float(modes.shape(x, derivative=k)[i])
             for i in range(modes.beta_l.size)]
    if with_rigid:
        funcs.insert(0, lambda x, k: float(modes.rigid_shape(x, derivative=k)))
    return funcs


@pytest.mark.parametrize("boundary", ["hub", "clamped", "pinned_pinned"])
def test_generalized_mass_is_identity(boundary):
    # Independent quadrature (quad at 1e-13 relative) of the hub + beam + tip mass form; the
    # module uses Gauss-Legendre and roots to ~1e-14, so 1e-10 is loose for exact modes but a
    # wrong boundary sign or normalization term gives errors of order 1e-3 or more.
    modes = beam_modes(ARM, n_modes=4, boundary=boundary)
    funcs = _shape_functions(modes, with_rigid=boundary == "hub")
    gram = np.array([[_inner(ARM, f, g, hub=boundary != "clamped") for g in funcs]
                     for f in funcs])
    np.testing.assert_allclose(gram, np.eye(len(funcs)), rtol=0, atol=1e-10)


def test_stiffness_is_diagonal():
    # int EI phi_i'' phi_j'' = omega_i^2 delta_ij (quad at 1e-12 of omega_max^2; 1e-9 of
    # omega_max^2 absorbs that quadrature noise, a wrong mode shape is off by O(1)).
    modes = beam_modes(ARM, n_modes=4, boundary="hub")
    l, n = ARM.length, 4
    scale = modes.omega.max() ** 2
    kk = np.array([[quad(lambda x: ARM.stiffness * np.prod(modes.ddphi(x)[[i, j]]), 0, l,
                         epsabs=1e-12 * scale, epsrel=1e-12, limit=200)[0] for j in range(n)]
                   for i in range(n)])
    np.testing.assert_allclose(kk / scale, np.diag(modes.omega**2) / scale, rtol=0, atol=1e-9)


def test_clamped_coupling_matches_boundary_identity():
    # m_theta_delta_i = EI phi_i''(0) / omega_ci^2 follows from the clamped eigenproblem and the
    # tip conditions (integrate x phi'''' by parts); it uses none of the module's quadrature.
    # Both sides are accurate to ~1e-13 relative, so 1e-9 relative is safe.
    model = clamped_frame(ARM, n_modes=5)
    modes = model.modes
    expected = ARM.stiffness * modes.ddphi(0.0) / modes.omega**2
    np.testing.assert_allclose(model.M[0, 1:], expected, rtol=1e-9)


@pytest.mark.parametrize("frame", ["clamped", "kwon_book"])
def test_assumed_modes_converge_from_above(frame):
    # Rayleigh-Ritz: with n assumed modes the first pinned frequency is an upper bound that
    # decreases with n; 10 clamped modes are within 1e-3 (brief).  The 1e-12 slack in the
    # bounds is the eigen-solver round-off (frequencies are computed to ~1e-14).
    exact = beam_modes(ARM, n_modes=3, boundary="hub").omega
    first = [model_frequencies(modal_model(ARM, frame=frame, n_modes=n))[0] for n in range(1, 11)]
    assert all(f >= exact[0] * (1 - 1e-12) for f in first)
    assert all(b <= a * (1 + 1e-12) for a, b in zip(first, first[1:]))
    assert first[-1] / exact[0] - 1 < 1e-3
    three = model_frequencies(modal_model(ARM, frame=frame, n_modes=10))[:3]
    np.testing.assert_array_less(exact * (1 - 1e-12), three)


def test_pinned_frame_is_diagonal_and_exact():
    # Eqs. (11)-(12): M = diag(J0, I), B = [1, phi'(0)]; its eigenfrequencies are the exact ones
    # (round-off only, 1e-12 relative).
    model = pinned_frame(ARM, n_modes=3)
    modes = beam_modes(ARM, n_modes=3)
    np.testing.assert_allclose(model.M, np.diag([ARM.total_inertia, 1, 1, 1]), rtol=0, atol=0)
    np.testing.assert_allclose(model.B[1:], modes.dphi0, rtol=1e-12)
    np.testing.assert_allclose(model_frequencies(model), modes.omega, rtol=1e-12)


def test_kwon_book_frame_tip_depends_on_rigid_coordinate_only():
    # psi_i(l) = 0 exactly by construction (a row of the boundary matrix); the evaluated value
    # is round-off, 1e-12 of the typical mode amplitude 1/sqrt(rho l) ~ 1.
    model = kwon_book_frame(ARM, n_modes=4)
    np.testing.assert_allclose(model.modes.phi_l, 0.0, atol=1e-12)
    np.testing.assert_array_equal(model.c_tip, [1.0, 0, 0, 0, 0])
    np.testing.assert_allclose(model.B[1:], model.c_joint[1:], rtol=0, atol=0)


def test_modelica_parameters_serializable_and_consistent():
    # The values handed to Modelica are plain floats/lists equal to the model (exact copies).
    params = modelica_parameters(ARM, frame="pinned", n_modes=3)
    json.dumps(params)
    modes = beam_modes(ARM, n_modes=3)
    assert params["J0"] == ARM.total_inertia
    assert params["omega"] == modes.omega.tolist()
    assert params["dphi0"] == modes.dphi0.tolist()
    # phiL is the tip-angle gain phi_i(l) / l of eq. (8), as the model's y_tip uses it
    np.testing.assert_allclose(params["phiL"], modes.phi(np.array([ARM.length]))[:, 0] / ARM.length, rtol=1e-12)
    clamped = modelica_parameters(ARM, frame="clamped", n_modes=2)
    np.testing.assert_allclose(clamped["phiL"], beam_modes(ARM, n_modes=2, boundary="clamped").phi_l / ARM.length,
                               rtol=1e-12)
    for frame in ("clamped", "kwon_book"):
        p = modelica_parameters(ARM, frame=frame, n_modes=2)
        assert np.shape(p["M"]) == (3, 3) and len(p["B"]) == 3


def test_kwon_book_fit_within_three_percent():
    # Brief: the two-parameter fit reproduces all four published frequencies within 3 %;
    # the hub-only fit misses the fourth by more (4.5 %), which is why EI is fitted too.
    fit = fit_kwon_book()
    assert max(abs(r) for r in fit.relative_residuals) < 0.03
    assert fit.beam.stiffness < 15.7535  # below the handbook 68.9 GPa (1 in)(3/16 in)^3 / 12
    hub_only = fit_kwon_book_hub()
    assert abs(hub_only.achieved[0] - 6.6) < 1e-9      # root found to 1e-14 in J_h
    assert hub_only.relative_residuals[3] > 0.03


def test_deluca_fit_exact():
    # Brief: three frequencies to 1e-4 Hz and J0 to 1e-4 kg m^2 (the square system is solved
    # to ~1e-15 relative).  The fitted hub inertia must land near the FLEXARM J02 = 6.35e-4
    # (5 % band: the fit gives 6.18e-4; a total-mass-like answer would not).
    fit = fit_deluca(reading="linear_density")
    np.testing.assert_allclose(fit.achieved[:3], [4.7175, 14.3949, 26.9193], rtol=0, atol=1e-4)
    assert abs(fit.achieved[3] - 0.3038) < 1e-4
    assert abs(fit.beam.total_inertia - 0.3038) < 1e-4
    assert abs(fit.beam.hub_inertia / 6.35e-4 - 1) < 0.05
    np.testing.assert_allclose(fit.beam.stiffness, 2.567, rtol=1e-3)  # documented value


def test_deluca_total_mass_reading_cannot_have_flexarm_length():
    # m l^2 / 3 = 0.340 > J0 at l = 0.7 m: infeasible, reported with the argument name.
    with pytest.raises(ValueError, match="length"):
        fit_deluca(reading="total_mass", length=0.7)


@pytest.mark.parametrize("kwargs, name", [
    (dict(length=-1.0, density=1.0, stiffness=1.0), "length"),
    (dict(length=1.0, density=1.0, stiffness=0.0), "stiffness"),
    (dict(length=1.0, density=math.nan, stiffness=1.0), "density"),
    (dict(length=1.0, density=1.0, stiffness=1.0, tip_mass=-0.1), "tip_mass"),
])
def test_bad_beam_raises(kwargs, name):
    with pytest.raises(ValueError, match=name):
        Beam(**kwargs)


@pytest.mark.parametrize("call", [
    lambda: frequency_roots(ARM, n_modes=0),
    lambda: beam_modes(ARM, n_modes=-2),
    lambda: modal_model(ARM, frame="clamped", n_modes=0),
    lambda: modelica_parameters(ARM, frame="pinned", n_modes=1.5),
])
def test_bad_n_modes_raises(call):
    with pytest.raises(ValueError, match="n_modes"):
        call()


def test_bad_frame_and_boundary_raise():
    with pytest.raises(ValueError, match="frame"):
        modal_model(ARM, frame="floating", n_modes=2)
    with pytest.raises(ValueError, match="boundary"):
        frequency_roots(ARM, n_modes=2, boundary="free")

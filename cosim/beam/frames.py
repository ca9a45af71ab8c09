"""Linear modal models ``M q'' + D q' + K q = B tau`` of a one-link flexible arm in three frames.

Every model has the generalized coordinates ``q = [theta, delta_1 .. delta_n]`` and two output
rows: ``c_tip`` gives the tip pointing angle ``y_tip = c_tip @ q`` (De Luca 2000, eq. 8) and
``c_joint`` the hub (motor encoder) angle ``theta_joint = c_joint @ q``.  With the total
displacement ``y(x, t) = x theta + sum phi_i(x) delta_i`` the kinetic energy (module
`cosim.beam.modes`) gives ``M``, the strain energy ``K``, and the virtual work of the hub torque,
``tau (d theta + sum phi_i'(0) d delta_i)``, gives ``B``.

``"clamped"``   De Luca 2000, eqs. (6)-(7), (9)-(10): assumed modes = clamped-free eigenfunctions
                with the tip body, unit beam + tip mass; ``theta`` is the hub angle.
``"pinned"``    De Luca 2000, eqs. (11)-(12): the exact modes of the hub system, orthonormal
                together with the rigid mode; ``M = I`` except ``M[0, 0] = J0``.
``"kwon_book"`` Kwon and Book 1994, eq. (1): ``theta`` is the angle of the line hub -> tip,
                assumed modes pinned-pinned with the hub and tip rotary inertias.
"""

from dataclasses import dataclass

import numpy as np
from scipy.linalg import eigh

from cosim.beam.modes import _check_n_modes, beam_modes

__all__ = ["FRAMES", "ModalModel", "clamped_frame", "pinned_frame", "kwon_book_frame",
           "modal_model", "model_frequencies", "modelica_parameters"]

FRAMES = ("clamped", "pinned", "kwon_book")


@dataclass(frozen=True)
class ModalModel:
    """``M q'' + D q' + K q = B tau``, ``y_tip = c_tip @ q``, ``theta_joint = c_joint @ q``.

    Attributes
    ----------
    frame : str
    M, D, K : ndarray, shape (n + 1, n + 1)
        Inertia (kg m^2 and normalized units), damping (zero: none is modelled), stiffness.
    B, c_tip, c_joint : ndarray, shape (n + 1,)
    modes : Modes
        The assumed (or exact) modes used.
    """

    frame: str
    M: np.ndarray
    D: np.ndarray
    K: np.ndarray
    B: np.ndarray
    c_tip: np.ndarray
    c_joint: np.ndarray
    modes: object


def _assemble(frame, modes, m_rr, m_rf, b_f, c_tip_f, c_joint_f):
    n = modes.beta_l.size
    M = np.eye(n + 1)
    M[0, 0], M[0, 1:], M[1:, 0] = m_rr, m_rf, m_rf
    K = np.diag(np.concatenate([[0.0], modes.omega**2]))
    return ModalModel(frame=frame, M=M, D=np.zeros((n + 1, n + 1)), K=K,
                      B=np.concatenate([[1.0], b_f]),
                      c_tip=np.concatenate([[1.0], c_tip_f]),
                      c_joint=np.concatenate([[1.0], c_joint_f]), modes=modes)


def clamped_frame(beam, *, n_modes):
    """Clamped frame, De Luca 2000 eqs. (6)-(10) for one link.

    ``m_theta_theta = J0``, ``m_theta_delta_i = int rho x phi_i + m_t l phi_i(l) + J_t phi_i'(l)``,
    ``M_delta_delta = I``, ``K = diag(omega_ci^2)`` (clamped-free with tip body), ``B = [1, 0..]``,
    ``y_tip = theta + sum phi_i(l) / l delta_i`` (eq. 8), joint angle ``theta``.

    Parameters
    ----------
    beam : Beam
    n_modes : int
        Number of clamped assumed modes, >= 1.

    Returns
    -------
    ModalModel
    """
    modes = beam_modes(beam, n_modes=n_modes, boundary="clamped")
    l = beam.length
    m_rf = modes.first_moment() + beam.tip_mass * l * modes.phi_l + beam.tip_inertia * modes.dphi_l
    zero = np.zeros(n_modes)
    return _assemble("clamped", modes, beam.total_inertia, m_rf, zero, modes.phi_l / l, zero)


def pinned_frame(beam, *, n_modes):
    """Pinned frame through the centre of mass, De Luca 2000 eqs. (11)-(12).

    ``J0 theta'' = tau``, ``delta_i'' + omega_i^2 delta_i = phi_i'(0) tau`` with the exact
    modes of the hub system; ``y_tip = theta + sum phi_i(l) / l delta_i`` (eq. 8) and the joint
    angle ``theta + sum phi_i'(0) delta_i``.

    Parameters
    ----------
    beam : Beam
    n_modes : int
        Number of flexible modes, >= 1.

    Returns
    -------
    ModalModel
    """
    modes = beam_modes(beam, n_modes=n_modes, boundary="hub")
    return _assemble("pinned", modes, beam.total_inertia, np.zeros(n_modes), modes.dphi0,
                     modes.phi_l / beam.length, modes.dphi0)


def kwon_book_frame(beam, *, n_modes):
    """Kwon and Book 1994, eq. (1): rigid coordinate through the end point, pinned-pinned modes.

    The rigid angle ``q_0`` is the angle of the line hub -> tip; the deflection from that line
    is ``sum psi_i(x) q_i`` with ``psi_i(0) = psi_i(l) = 0`` (geometric pinned-pinned
    conditions, Sec. 2, Fig. 2c) and, as the paper says ("more accurate boundary conditions
    ... reflecting the joint hub-inertia and the end-mass"), the moment conditions
    ``EI psi''(0) + J_h omega^2 psi'(0) = 0``, ``EI psi''(l) = J_e omega^2 psi'(l)``; the end
    mass cannot translate relative to the line, so only its rotary inertia enters the modes.
    Normalizing ``J_h psi'(0)^2 + int rho psi^2 + J_e psi'(l)^2 = 1`` gives, in eq. (1),

        M_rr = J0,   M_rf,i = J_h psi_i'(0) + int rho x psi_i dx + J_e psi_i'(l),
        M_ff = I,    K_ff = diag(omega_pp,i^2),   K_rr = K_rf = 0,   D = 0 (Sec. 2),
        B_r = 1,     B_f,i = psi_i'(0),

    and the end point ``l q_0`` depends on ``q_0`` alone: ``c_tip = [1, 0, ..]``, joint angle
    ``q_0 + sum psi_i'(0) q_i``.  (The paper defers the matrices to its ref. [7]; these follow
    from its Sec. 2 description and Lagrange's equations.)

    Parameters
    ----------
    beam : Beam
    n_modes : int
        Number of pinned-pinned assumed modes, >= 1.

    Returns
    -------
    ModalModel
    """
    modes = beam_modes(beam, n_modes=n_modes, boundary="pinned_pinned")
    m_rf = beam.hub_inertia * modes.dphi0 + modes.first_moment() + beam.tip_inertia * modes.dphi_l
    return _assemble("kwon_book", modes, beam.total_inertia, m_rf, modes.dphi0,
                     np.zeros(n_modes), modes.dphi0)


def modal_model(beam, *, frame, n_modes):
    """The `ModalModel` of ``frame`` in {"clamped", "pinned", "kwon_book"}.

    Parameters
    ----------
    beam : Beam
    frame : str
    n_modes : int

    Returns
    -------
    ModalModel
    """
    builders = {"clamped": clamped_frame, "pinned": pinned_frame, "kwon_book": kwon_book_frame}
    if frame not in builders:
        raise ValueError(f"frame must be one of {FRAMES}, got {frame!r}")
    _check_n_modes(n_modes)
    return builders[frame](beam, n_modes=n_modes)


def model_frequencies(model):
    """Flexible eigenfrequencies (rad/s) of ``det(K - omega^2 M) = 0``, rigid zero dropped.

    Parameters
    ----------
    model : ModalModel

    Returns
    -------
    ndarray, shape (n,)
        Increasing; for assumed-mode frames, upper bounds of the exact ones (Rayleigh-Ritz).
    """
    eigenvalues = eigh(model.K, model.M, eigvals_only=True)
    return np.sqrt(np.clip(np.sort(eigenvalues)[1:], 0.0, None))


def modelica_parameters(beam, *, frame, n_modes):
    """Parameter values for the Modelica models, so models and planners share one source.

    Parameters
    ----------
    beam : Beam
    frame : {"clamped", "pinned", "kwon_book"}
    n_modes : int

    Returns
    -------
    dict
        Always ``n`` (int), ``l`` (m), ``J0`` (kg m^2), ``omega`` (rad/s, list: the modal
        frequencies of ``K``), ``M``, ``K``, ``D`` (nested lists), ``B``, ``C_tip``, ``C_joint``
        (lists).  ``"pinned"`` adds ``dphi0`` and ``phiL`` (eqs. 8, 12); ``"clamped"`` adds
        ``m_theta_delta`` and ``phiL``; ``"kwon_book"`` adds ``M_rf`` and ``dphi0``.  ``phiL`` is
        the tip-angle gain ``phi_i(l) / l`` of eq. (8), i.e. ``C_tip[1:]`` (not ``phi_i(l)``).
    """
    model = modal_model(beam, frame=frame, n_modes=n_modes)
    modes = model.modes
    out = {"n": int(n_modes), "l": float(beam.length), "J0": float(beam.total_inertia),
           "omega": modes.omega.tolist(), "M": model.M.tolist(), "K": model.K.tolist(),
           "D": model.D.tolist(), "B": model.B.tolist(), "C_tip": model.c_tip.tolist(),
           "C_joint": model.c_joint.tolist()}
    if frame == "pinned":
        out.update(dphi0=modes.dphi0.tolist(), phiL=model.c_tip[1:].tolist())
    elif frame == "clamped":
        out.update(m_theta_delta=model.M[0, 1:].tolist(), phiL=model.c_tip[1:].tolist())
    else:
        out.update(M_rf=model.M[0, 1:].tolist(), dphi0=modes.dphi0.tolist())
    return out

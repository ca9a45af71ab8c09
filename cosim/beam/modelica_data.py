"""The paper arms as Modelica example models, written from the beam solver (one source of truth).

``cosim beam-data`` writes ``modelica/FlexArms/Examples/<Arm>.mo``: each extends a FlexibleLink
model with the modal data that :func:`cosim.beam.modelica_parameters` computes from the fitted
beam, so a model and a planner reading the same function can never disagree.

Numbers are written with 12 significant digits (:func:`cosim.generated_text.format_number`):
the beam solver's roots and mode shapes are accurate to about 1e-14 relative, and other machines'
libm and BLAS move the last one or two of the 17 digits that ``repr`` would write (4e-15 relative
was seen), so 12 digits are well inside the accuracy and well above that noise. A test checks
with :func:`stale_examples` that the files in the repository hold the numbers this module
computes now, to that precision (not to the last bit).
"""

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from cosim.beam.fits import fit_deluca, fit_kwon_book
from cosim.beam.frames import modal_model, modelica_parameters
from cosim.generated_text import format_number, numeric_mismatches

__all__ = ["ARMS", "example_source", "write_examples", "stale_examples", "EXAMPLES_DIR", "KWON_BOOK_THICKNESS"]

EXAMPLES_DIR = Path(__file__).resolve().parents[2] / "modelica" / "FlexArms" / "Examples"
KWON_BOOK_THICKNESS = 3 / 16 * 0.0254  # m: the strain is h/2 times the curvature


@dataclass(frozen=True)
class Arm:
    """A paper arm: which model it extends, its beam fit, frame and number of modes."""

    base: str
    fit: object
    frame: str
    n_modes: int
    description: str
    source: str
    extra: dict = field(default_factory=dict)


ARMS = {
    "DeLucaOneLink": Arm("FlexArms.FlexibleLink.OneLinkModal", fit_deluca, "pinned", 3,
                         "De Luca (2000) one-link arm (FLEXARM forearm), pinned frame, 3 modes",
                         "De Luca (2000), section 5.1: J0 = 0.3038 kg m^2, omega = 4.7175, 14.3949, "
                         "26.9193 Hz; beam of fit_deluca() (linear density 2.0825 kg/m, l = 0.7 m)"),
    "KwonBookArm": Arm("FlexArms.FlexibleLink.OneLinkAssumedModes", fit_kwon_book, "kwon_book", 4,
                       "Kwon and Book (1994) arm, 4 pinned-pinned assumed modes (the plant)",
                       "Kwon and Book (1994), section 7: aluminium beam 47 x 1 x 3/16 in, 0.1 lb end "
                       "mass, 6.6, 16.6, 41.8, 81.9 Hz; hub inertia and EI of fit_kwon_book()",
                       {"strain": True}),
    "KwonBookArm2": Arm("FlexArms.FlexibleLink.OneLinkAssumedModes", fit_kwon_book, "kwon_book", 2,
                        "Kwon and Book (1994) arm, 2 assumed modes (the inverse-dynamics model)",
                        "as KwonBookArm, truncated to 2 modes", {"strain": True}),
}


def _num(x):
    return format_number(x)


def _vector(values):
    return "{" + ", ".join(_num(v) for v in values) + "}"


def _matrix(rows):
    return "[" + "; ".join(", ".join(_num(v) for v in row) for row in rows) + "]"


def _modal_arguments(params):
    return [f"n = {params['n']}", f"J0 = {_num(params['J0'])}", f"omega = {_vector(params['omega'])}",
            f"dphi0 = {_vector(params['dphi0'])}", f"phiL = {_vector(params['phiL'])}"]


def _strain_vectors(arm, beam):
    modes = modal_model(beam, frame=arm.frame, n_modes=arm.n_modes).modes
    half = KWON_BOOK_THICKNESS / 2
    base = np.concatenate([[0.0], half * modes.ddphi(0.0)])
    mid_span = np.concatenate([[0.0], half * modes.ddphi(beam.length / 2)])
    return base, mid_span


def _strings(values):
    return "{" + ", ".join(f'"{v}"' for v in values) + "}"


def _units(n):
    """Per-element units of the assumed-mode arrays: rigid angle first, then n modal amplitudes.

    A modal amplitude of mass-normalised modes is in m.kg(1/2), which neither Modelica 3.6 nor FMI 2.0
    can write (integer exponents only): those elements get no unit (""); the modal block of M, D, K
    is in 1, 1/s, 1/s2.
    """
    def matrix(corner, modal):
        rows = [[corner] + [""] * n] + [[""] + [modal] * n for _ in range(n)]
        return "{" + ", ".join(_strings(row) for row in rows) + "}"
    units = {"q": ["rad"], "dq": ["rad/s"], "q_start": ["rad"], "B": ["1"], "C_joint": ["1"], "C_tip": ["1"],
             "C_strain_base": ["1/rad"], "C_strain_mid": ["1/rad"]}
    units = {name: _strings(first + [""] * n) for name, first in units.items()}
    units.update(M=matrix("kg.m2", "1"), D=matrix("N.m.s/rad", "1/s"), K=matrix("N.m/rad", "1/s2"))
    return units


def _assumed_arguments(arm, beam, params):
    values = {"M": _matrix(params["M"]), "D": _matrix(params["D"]), "K": _matrix(params["K"]),
              "B": _vector(params["B"]), "C_joint": _vector(params["C_joint"]), "C_tip": _vector(params["C_tip"])}
    if arm.extra.get("strain"):
        base, mid_span = _strain_vectors(arm, beam)
        values.update(C_strain_base=_vector(base), C_strain_mid=_vector(mid_span))
    units = _units(params["n"])
    args = [f"n = {params['n']}", f"l = {_num(params['l'])}"]
    args += [f"{name}(unit = {units[name]}) = {value}" for name, value in values.items()]
    return args + [f"{name}(unit = {units[name]})" for name in ("q", "dq", "q_start")]


def _frequency_text(arm, params):
    """The model's flexible (free, hub-actuated) frequencies; for assumed modes also those of
    the shape functions alone (sqrt(K_ii), the pinned-pinned constrained frequencies)."""
    hz = lambda ws: ", ".join(f"{w / (2 * np.pi):.4f}" for w in ws)
    if arm.frame == "pinned":
        return f"Flexible frequencies of this model: {hz(params['omega'])} Hz"
    w2 = np.sort(np.linalg.eigvals(np.linalg.solve(np.asarray(params["M"]), np.asarray(params["K"]))).real)
    return (f"Flexible frequencies of this model (eigenvalues of K, M): {hz(np.sqrt(w2[1:]))} Hz; of its "
            f"pinned-pinned shape functions alone (sqrt(K_ii)): {hz(params['omega'])} Hz")


def example_source(name):
    """The Modelica text of example ``name`` (a key of :data:`ARMS`)."""
    arm = ARMS[name]
    beam = arm.fit().beam
    params = modelica_parameters(beam, frame=arm.frame, n_modes=arm.n_modes)
    args = _modal_arguments(params) if arm.frame == "pinned" else _assumed_arguments(arm, beam, params)
    freqs = _frequency_text(arm, params)
    body = ",\n    ".join(args)
    return f'''within FlexArms.Examples;
model {name} "{arm.description}"
  // generated by `cosim beam-data` (cosim/beam/modelica_data.py) from the beam solver: do not edit
  extends {arm.base}(
    {body});
  annotation(
    experiment(StopTime=2, Interval=0.001, Tolerance=1e-8),
    Documentation(info="<html><p>{arm.source}.</p><p>Beam: length {beam.length:.6g} m, density
{beam.density:.6g} kg/m, EI {beam.stiffness:.6g} N m^2, hub {beam.hub_inertia:.6g} kg m^2, tip mass
{beam.tip_mass:.6g} kg, tip inertia {beam.tip_inertia:.6g} kg m^2. {freqs}.</p></html>"));
end {name};
'''


def _package_source():
    return '''within FlexArms;
package Examples "The arms of the papers, with their published data (generated by cosim beam-data)"
  annotation(Documentation(info="<html><p>One model per arm of the papers: the flexible-link classes of
<code>FlexArms.FlexibleLink</code> with the modal data that <code>cosim.beam</code> computes from the
published beam data. Written by <code>cosim beam-data</code> (cosim/beam/modelica_data.py): do not
edit.</p></html>"));
end Examples;
'''


def write_examples(directory=EXAMPLES_DIR):
    """Write every example of :data:`ARMS` plus ``package.mo`` and ``package.order``; return the paths."""
    from cosim.traces.io import atomic_path

    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    files = {f"{name}.mo": example_source(name) for name in ARMS}
    files["package.mo"] = _package_source()
    files["package.order"] = "".join(f"{name}\n" for name in ARMS)
    for fname, text in files.items():
        with atomic_path(directory / fname) as tmp:
            tmp.write_text(text)
    return [directory / f for f in files]


def stale_examples(directory=EXAMPLES_DIR):
    """The example files that do not hold what :func:`example_source` computes now.

    Returns
    -------
    dict
        ``{file name: [reasons]}``, empty when every file is up to date (numbers compared by
        :func:`cosim.generated_text.numeric_mismatches`, a missing file is stale).
    """
    stale = {}
    for name in ARMS:
        path = Path(directory) / f"{name}.mo"
        if not path.is_file():
            stale[path.name] = ["missing"]
            continue
        problems = numeric_mismatches(path.read_text(), example_source(name))
        if problems:
            stale[path.name] = problems
    return stale

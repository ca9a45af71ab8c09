"""The flat model: variables with their FMI metadata and the residual equations in CasADi SX."""

from dataclasses import dataclass, field

import casadi as ca

__all__ = ["Variable", "FlatModel"]


@dataclass
class Variable:
    """One scalar model variable.

    Attributes
    ----------
    name : str
        Flat Modelica name (``q``, ``x[2]``, ``der(q)``).
    kind : str
        ``state``, ``derivative``, ``algebraic``, ``input``, ``parameter``,
        ``calculated_parameter`` or ``constant``.
    start : float or None
        Literal start value (or value of a parameter); None when it is calculated.
    output : bool
        True when the Modelica variable has the ``output`` prefix.
    """

    name: str
    kind: str
    start: float | None = None
    output: bool = False
    type_name: str = "Real"
    unit: str | None = None
    display_unit: str | None = None
    quantity: str | None = None
    min: float | None = None
    max: float | None = None
    description: str = ""


@dataclass
class FlatModel:
    """A model flattened to scalars, ready for causalization.

    The symbols ``x, dx, w, u, p, pc`` (SX column vectors) follow the order of the
    corresponding variable lists. ``residuals(t, x, dx, w, u, p, pc) = 0`` are the equations;
    ``pc_values`` gives the calculated parameters and ``x_start`` the state starts as
    expressions of ``p`` only.
    """

    class_name: str
    description: str
    documentation: str
    experiment: dict
    states: list
    derivatives: list
    algebraics: list
    inputs: list
    parameters: list
    calculated: list
    constants: list
    t: ca.SX
    x: ca.SX
    dx: ca.SX
    w: ca.SX
    u: ca.SX
    p: ca.SX
    pc: ca.SX
    residuals: ca.SX
    pc_values: ca.SX
    x_start: ca.SX
    x_start_calculated: list = field(default_factory=list)
    asserts: list = field(default_factory=list)  # (index in algebraics, message) of each assert

    @property
    def model_identifier(self):
        """FMI modelIdentifier: the class name with dots replaced by underscores."""
        return self.class_name.replace(".", "_")

    def real_variables(self):
        """All Real variables in value-reference order (x, dx, u, w, p, pc)."""
        return (self.states + self.derivatives + self.inputs + self.algebraics
                + self.parameters + self.calculated)

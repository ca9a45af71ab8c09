"""Modelica front end: pymoca flattening, mended where pymoca 0.12 falls short, into a FlatModel.

Mends (each covered by a test):

- array literals holding component references (``der(x) = {v, -x[2]}``, ``start = {x0, 0}``):
  pymoca looks the elements up before they are generated (KeyError);
- division: pymoca maps ``/`` to ``MX.__div__``, which CasADi 3.8 removed;
- functions declared inside a package: CasADi rejects the dotted name ``Pkg.f``;
- ``diagonal(v)`` of a symbolic vector (a parameter array): pymoca only takes numeric lists;
- ``a*b`` of two vectors is Modelica's scalar product; pymoca attempts a matrix product.

The mends live in a subclass of pymoca's generator: nothing of pymoca or CasADi is patched (its
operator table and ``casadi.Function`` stay as they are, in this process and any other).
"""

import math
import warnings

import casadi as ca
import numpy as np
from pymoca import ast
from pymoca.backends.casadi import generator as pm_gen
from pymoca.tree import ModelicaError, flatten

from cosim.compiler.flatmodel import FlatModel, Variable
from cosim.compiler.diagnostics import undeclared_name_error, unknown_function_error
from cosim.compiler.library import find_class, function_names, source_places
from cosim.compiler.units import derivative_unit
from cosim.errors import InitializationWarning, UnknownClassError, UnsupportedConstructError

__all__ = ["flatten_class"]


class _Generator(pm_gen.Generator):
    """pymoca's CasADi generator with array literals, division, products, ``diagonal`` and
    package functions mended (see the module docstring)."""

    def exitArray(self, tree):
        values = [self.get_mx(e) for e in tree.values]
        symbolic = [v for v in values if isinstance(v, (ca.MX, ca.SX))]
        if symbolic:
            if all(v.shape == (1, 1) for v in symbolic):
                values = ca.vertcat(*values)
            else:
                values = ca.horzcat(*values).T
        self.src[tree] = values

    def exitExpression(self, tree):
        op = tree.operator.name if isinstance(tree.operator, ast.ComponentRef) else tree.operator
        if op == "/" and len(tree.operands) == 2:  # pymoca's OP_MAP says __div__
            a, b = (ca.MX(self.get_mx(o)) for o in tree.operands)
            self.src[tree] = a / b
            return
        if op == "*" and len(tree.operands) == 2:
            a, b = (self.get_mx(o) for o in tree.operands)
            if all(isinstance(v, (ca.MX, ca.SX)) and v.shape[1] == 1 and v.shape[0] > 1 for v in (a, b)):
                self.src[tree] = ca.dot(a, b)
                return
        if op == "diagonal" and len(tree.operands) == 1:
            diag = self.get_mx(tree.operands[0])
            if isinstance(diag, (ca.MX, ca.SX, ca.DM)):
                self.src[tree] = ca.diag(diag)
                return
        super().exitExpression(tree)

    def get_function(self, function_name):
        """pymoca's, with the CasADi function named ``Pkg_f`` for the Modelica ``Pkg.f``."""
        tree = self.root.classes.get(function_name) if function_name not in self.functions else None
        if tree is None or "." not in tree.name:
            return super().get_function(function_name)
        dotted = tree.name
        tree.name = dotted.replace(".", "_")  # our flattened tree only, for this one call
        try:
            return super().get_function(function_name)
        finally:
            tree.name = dotted


def _find_base(tree, scope, ref):
    """The class an extends clause names, looked up from the enclosing packages outwards."""
    name = ".".join(ref.to_tuple())
    parts = scope.split(".")
    for depth in range(len(parts), -1, -1):
        candidate = ".".join(parts[:depth] + [name])
        try:
            return candidate, find_class(tree, candidate)
        except UnknownClassError:
            continue
    return None, None


def _declarations(tree, cls, class_name, seen=None):
    """Declared symbols of ``cls`` and of the classes it extends (name -> ast.Symbol)."""
    seen = set() if seen is None else seen
    if class_name in seen:
        return {}
    seen.add(class_name)
    found = {}
    scope = class_name.rpartition(".")[0]
    for ext in getattr(cls, "extends", []):
        base_name, base = _find_base(tree, scope, ext.component)
        if base is not None:
            found.update(_declarations(tree, base, base_name, seen))
    found.update(cls.symbols)
    return found


def _resolved_dimension(dim, flat_cls):
    """A declared dimension as a Primary: literal, or the value of the parameter it names."""
    if isinstance(dim, ast.Primary):
        return dim
    if isinstance(dim, ast.ComponentRef) and dim.name in flat_cls.symbols:
        value = flat_cls.symbols[dim.name].value
        if isinstance(value, ast.Primary) and isinstance(value.value, (int, float)):
            return ast.Primary(value=int(value.value))
    return None


def _restore_dimensions(sym, decl, flat_cls):
    if _is_array(sym) or not _is_array(decl):
        return
    dims = [[_resolved_dimension(d, flat_cls) for d in row] for row in decl.dimensions]
    if all(d is not None for row in dims for d in row):
        sym.dimensions = dims


def _restore_declarations(tree, cls, class_name, flat_cls):
    """Put back what pymoca drops for symbols declared with a user type: the input/output
    prefixes, the description, and the array dimensions."""
    declared = _declarations(tree, cls, class_name)
    for name, sym in flat_cls.symbols.items():
        decl = declared.get(name.split("[")[0])
        if decl is None:
            continue
        _restore_dimensions(sym, decl, flat_cls)
        for prefix in ("input", "output"):
            if prefix in decl.prefixes and prefix not in sym.prefixes:
                sym.prefixes.append(prefix)
        if decl.comment and not sym.comment:
            sym.comment = decl.comment


ASSERT_PREFIX = "_assert_"


def _lift_asserts(flat_cls, class_name):
    """Replace each ``assert(condition, message)`` by ``_assert_k = if condition then 1 else 0``.

    The indicator ``_assert_k`` is an algebraic variable like any other; the FMU checks it at
    every evaluation and fails with the message where it is 0. Returns the messages.
    """
    messages, kept = [], []
    for eq in flat_cls.equations:
        if type(eq).__name__ != "Function" or eq.name != "assert":
            kept.append(eq)
            continue
        args = eq.arguments
        msg = args[1] if len(args) == 2 else None
        if not (isinstance(msg, ast.Primary) and isinstance(msg.value, str)):
            raise UnsupportedConstructError(
                f"{class_name}: unsupported construct: assert needs exactly a condition and a literal message")
        name = f"{ASSERT_PREFIX}{len(messages) + 1}"
        flat_cls.symbols[name] = ast.Symbol(name=name, type=ast.ComponentRef(name="Real"),
                                            comment=f"assert: {msg.value}", order=len(flat_cls.symbols),
                                            unit=ast.Primary(value="1"))
        kept.append(ast.Equation(left=ast.ComponentRef(name=name), right=ast.IfExpression(
            conditions=[args[0]], expressions=[ast.Primary(value=1.0), ast.Primary(value=0.0)])))
        messages.append(msg.value)
    flat_cls.equations = kept
    return messages


def _generate(tree, class_name):
    flat = flatten(tree, ast.ComponentRef.from_string(class_name))
    _reject_unsupported(flat, class_name)
    _lift_asserts(flat.classes[class_name], class_name)
    _restore_declarations(tree, find_class(tree, class_name), class_name, flat.classes[class_name])
    gen = _Generator(flat, class_name, pm_gen._merge_default_options(None))
    try:
        pm_gen.GeneratorWalker().walk(gen, flat)
    except KeyError as exc:
        raise _undeclared(tree, class_name, flat, exc) from None
    except Exception as exc:  # pymoca raises a bare Exception for an unknown function
        if not str(exc).startswith("Unknown function "):
            raise
        name = str(exc).removeprefix("Unknown function ").strip()
        raise unknown_function_error(name, class_name, source_places(tree, _lineage(tree, class_name)),
                                     function_names(tree)) from None
    gen.model.simplify({"expand_vectors": True})
    return flat, gen.model


def _lineage(tree, class_name, seen=None):
    """``class_name`` and every class it extends, directly or not (full names)."""
    seen = [] if seen is None else seen
    if class_name in seen:
        return seen
    seen.append(class_name)
    cls = find_class(tree, class_name)
    for ext in getattr(cls, "extends", []):
        base_name, _ = _find_base(tree, class_name.rpartition(".")[0], ext.component)
        if base_name:
            _lineage(tree, base_name, seen)
    return seen


def _undeclared(tree, class_name, flat, exc):
    """A KeyError of pymoca's generator as the error naming the undeclared name and its line."""
    name = exc.args[0] if exc.args and isinstance(exc.args[0], str) else None
    declared = flat.classes[class_name].symbols
    if name is None or name in declared:
        return exc
    return undeclared_name_error(name, class_name, source_places(tree, _lineage(tree, class_name)), declared)


def _reject_unsupported(flat, class_name):
    cls = flat.classes[class_name]
    for eq in list(cls.equations) + list(cls.initial_equations):
        kind = type(eq).__name__
        if kind == "WhenEquation":
            raise UnsupportedConstructError(
                f"{class_name}: unsupported construct: when-equation (events are not supported)")
    if cls.initial_equations:
        raise UnsupportedConstructError(
            f"{class_name}: unsupported construct: initial equations (give start values with fixed = true instead)")
    if cls.statements or cls.initial_statements:
        raise UnsupportedConstructError(
            f"{class_name}: unsupported construct: algorithm section (write equations)")


def _number(value):
    if isinstance(value, (ca.MX, ca.SX, ca.DM)):
        if isinstance(value, ca.DM) or value.is_constant():
            return float(ca.DM(ca.evalf(value)) if not isinstance(value, ca.DM) else value)
        return None
    if isinstance(value, (list, tuple, np.ndarray)):
        return None
    try:
        v = float(value)
    except (TypeError, ValueError):
        return None
    return v


def _attr(v, name):
    value = getattr(v, name, None)
    if isinstance(value, float) and math.isinf(value):
        return None
    if isinstance(value, str) and value == "":
        return None
    return value


def _declared(symbols, name, key):
    """An attribute of the declaration of ``name`` (``q``, ``q[2]``, ``M[1,2]``) in the flat class:
    pymoca keeps the unit, quantity and displayUnit of a user type there, and an array of them
    (``unit = {"rad", "m"}``) element by element, but drops both from array elements."""
    base, _, index = name.partition("[")
    attr = getattr(symbols.get(base), key, None)
    for i in (int(k) for k in index.rstrip("]").split(",") if k.strip()):
        if not isinstance(attr, ast.Array):
            break
        attr = attr.values[i - 1] if 0 < i <= len(attr.values) else None
    value = getattr(attr, "value", None)
    return value if isinstance(value, str) and value else None


def _meta(var, kind, symbols, output=False, start=None):
    name = var.symbol.name()
    base = name.split("[")[0]
    if base.startswith("der("):
        base = base[4:].rstrip(")").split("[")[0]
    type_name = {bool: "Boolean", int: "Integer"}.get(var.python_type, "Real")
    sym = symbols.get(base)

    def attr(key):  # a derivative's unit is set from its state's (_fix_derivative_units)
        return _attr(var, key) or (None if kind == "derivative" else _declared(symbols, name, key))

    return Variable(
        name=name, kind=kind, start=start, output=output, type_name=type_name,
        unit=attr("unit"), display_unit=attr("displayUnit"),
        quantity=attr("quantity"), min=_num_or_none(_attr(var, "min")),
        max=_num_or_none(_attr(var, "max")), description=sym.comment if sym is not None else "")


def _num_or_none(value):
    return None if value is None else _number(value)


def flatten_class(tree, class_name):
    """Flatten ``class_name`` of a parsed library into a :class:`FlatModel`.

    Parameters
    ----------
    tree : pymoca.ast.Tree
        From :func:`cosim.compiler.library.parse_library`.
    class_name : str
        Full Modelica class name, e.g. ``FlexArms.ElasticJoint.OneLink``.

    Returns
    -------
    FlatModel

    Raises
    ------
    UnknownClassError, UnsupportedConstructError
    """
    cls = find_class(tree, class_name)
    try:
        flat, model = _generate(tree, class_name)
    except (UnsupportedConstructError,):
        raise
    except NotImplementedError as exc:
        raise UnsupportedConstructError(f"{class_name}: unsupported construct: {exc}") from None
    except ModelicaError as exc:
        raise UnsupportedConstructError(f"{class_name}: {exc}") from None
    flat_cls = flat.classes[class_name]
    return _build(class_name, cls, model, dict(flat_cls.symbols))


def _is_array(sym):
    dims = getattr(sym, "dimensions", None) or []
    flat_dims = [d for row in dims for d in (row if isinstance(row, list) else [row])]
    return any(not (isinstance(d, ast.Primary) and d.value is None) for d in flat_dims)


def _split_parameters(model):
    """Numeric Real parameters, dependent Real parameters, and structural Integer/Boolean ones."""
    independent, dependent, structural = [], [], []
    for par in model.parameters:
        value = par.value
        if par.python_type in (int, bool):
            structural.append(par)
        elif _number(value) is not None and not (isinstance(value, float) and math.isnan(value)):
            independent.append(par)
        elif isinstance(value, float) and math.isnan(value):
            par.value = _number(par.start) or 0.0
            independent.append(par)
        else:
            dependent.append(par)
    return independent, dependent, structural


def _warn_unfixed_states(class_name, model):
    """Each state needs fixed = true for its start value to be an initial condition in Modelica."""
    loose = [v.symbol.name() for v in model.states if not _number(v.fixed)]
    if loose:
        warnings.warn(f"{class_name}: state{'s' if len(loose) > 1 else ''} {', '.join(loose)} without "
                      "fixed = true: the start value is used as the initial condition, but Modelica leaves it "
                      "free (other tools report the initialization as underdetermined)",
                      InitializationWarning, stacklevel=3)


def _build(class_name, cls, model, comments):
    """``comments``: the flat class's symbols by declared name (comments, units)."""
    _warn_unfixed_states(class_name, model)
    independent, dependent, structural = _split_parameters(model)
    outputs = {name.split("[")[0] for name in model.outputs}
    mx = {
        "t": model.time,
        "x": [v.symbol for v in model.states],
        "dx": [v.symbol for v in model.der_states],
        "w": [v.symbol for v in model.alg_states],
        "u": [v.symbol for v in model.inputs],
        "p": [v.symbol for v in independent],
        "pc": [v.symbol for v in dependent],
        "k": [v.symbol for v in structural] + [v.symbol for v in model.constants],
    }
    k_values = [_number(v.value) for v in structural + list(model.constants)]
    # SX symbols carry the Modelica names, so messages print equations as the user wrote them
    sx = {key: ca.vertcat(*[ca.SX.sym(s.name()) for s in val]) if val else ca.SX(0, 1)
          for key, val in mx.items() if key != "t"}
    sx["t"] = ca.SX.sym("time")

    def to_sx(expressions, name):
        args = [mx["t"]] + [ca.vertcat(*mx[k]) for k in ("x", "dx", "w", "u", "p", "pc", "k")]
        fun = ca.Function(name, args, [ca.vertcat(*expressions)], {"allow_free": False}).expand()
        return fun(sx["t"], sx["x"], sx["dx"], sx["w"], sx["u"], sx["p"], sx["pc"],
                   ca.DM(k_values) if k_values else ca.DM.zeros(0, 1))

    residuals = to_sx([ca.MX(e) for e in model.equations], "residuals")
    pc_values = _resolve_dependent(to_sx([ca.MX(v.value) for v in dependent], "pc"), sx)
    starts, calculated_starts = [], []
    for v in model.states:
        value = _number(v.start)
        calculated_starts.append(value is None)
        starts.append(ca.MX(v.start) if value is None else ca.MX(value))
    x_start = ca.substitute(to_sx(starts, "x_start"), sx["pc"], pc_values)

    flat = FlatModel(
        class_name=class_name,
        description=cls.comment or "",
        documentation=_annotation_string(cls, "Documentation", "info"),
        experiment=_experiment(cls),
        states=[_meta(v, "state", comments, v.symbol.name().split("[")[0] in outputs,
                      None if calc else float(ca.evalf(x_start[i])))
                for i, (v, calc) in enumerate(zip(model.states, calculated_starts))],
        derivatives=[_meta(v, "derivative", comments) for v in model.der_states],
        algebraics=[_meta(v, "algebraic", comments, v.symbol.name().split("[")[0] in outputs)
                    for v in model.alg_states],
        inputs=[_meta(v, "input", comments, start=_number(v.start) or 0.0) for v in model.inputs],
        parameters=[_meta(v, "parameter", comments, start=_number(v.value)) for v in independent],
        calculated=[_meta(v, "calculated_parameter", comments) for v in dependent],
        constants=[_meta(v, "constant", comments, start=val)
                   for v, val in zip(structural + list(model.constants), k_values)],
        t=sx["t"], x=sx["x"], dx=sx["dx"], w=sx["w"], u=sx["u"], p=sx["p"], pc=sx["pc"],
        residuals=residuals, pc_values=pc_values, x_start=x_start,
        x_start_calculated=calculated_starts,
        asserts=[(i, comments[v.symbol.name()].comment[len("assert: "):]) for i, v in enumerate(model.alg_states)
                 if v.symbol.name().startswith(ASSERT_PREFIX)],
    )
    _fix_derivative_units(flat)
    return flat


def _resolve_dependent(values, sx):
    """Express calculated parameters through independent parameters only."""
    for _ in range(values.numel() + 1):
        if not ca.depends_on(values, sx["pc"]):
            return values
        values = ca.substitute(values, sx["pc"], values)
    raise UnsupportedConstructError("parameter bindings form a cycle")


def _fix_derivative_units(flat):
    for state, der in zip(flat.states, flat.derivatives):
        der.description = f"time derivative of {state.name}"
        if state.unit:
            der.unit = derivative_unit(state.unit)


def _modification_args(modification):
    for arg in getattr(modification, "arguments", []):
        value = arg.value
        if isinstance(value, ast.ElementModification):
            yield value.component.name, value.modifications


def _annotation_string(cls, section, key):
    for name, mods in _modification_args(cls.annotation):
        if name != section:
            continue
        for mod in mods:
            for sub, values in _modification_args(mod):
                if sub == key and values:
                    return str(getattr(values[0], "value", values[0])).strip('"')
    return ""


def _experiment(cls):
    result = {}
    for name, mods in _modification_args(cls.annotation):
        if name != "experiment":
            continue
        for mod in mods:
            for key, values in _modification_args(mod):
                if values and _number(getattr(values[0], "value", None)) is not None:
                    result[key] = float(values[0].value)
    return result

"""FMI 2.0 variable types: which batched call serves each, and the checked conversion of scenario
values (parameters, start values, table columns) to a variable's type.

Recording: Real, Integer, Enumeration and Boolean values go into the numeric result as float64
(int32 and Enumeration values exactly, Boolean as 0 / 1). String values cannot: they are recorded
as a change log (time, value) per String variable, written beside the result (``strings.csv``).
"""

import numpy as np

from cosim.errors import WiringError

__all__ = ["GROUPS", "group_of", "coerce_start_value", "check_table_column", "INT32"]

#: numeric groups and the FMI call suffix serving them (Enumeration goes through fmi2GetInteger)
GROUPS = {"real": "Real", "int": "Integer", "bool": "Boolean"}
_GROUP_OF = {"Real": "real", "Integer": "int", "Enumeration": "int", "Boolean": "bool", "String": "string"}
INT32 = (-2**31, 2**31 - 1)


def group_of(var):
    """'real', 'int' (Integer, Enumeration), 'bool' or 'string' for an fmpy ScalarVariable."""
    return _GROUP_OF[var.type]


def _enum_items(var):
    declared = getattr(var, "declaredType", None)
    return {item.name: int(item.value) for item in getattr(declared, "items", None) or []}


def coerce_start_value(var, value, where):
    """``value`` (from a TOML file) as the Python value for ``var``'s type.

    Real takes int or float; Integer an integer (a float only when integral) within int32;
    Enumeration an integer that is an item's value, or an item's name; Boolean true / false;
    String a string. Anything else is refused with both types named.

    Raises
    ------
    WiringError
    """
    kind = var.type
    bad = WiringError(f"{where}: {var.name} is {kind}; the value {value!r} ({type(value).__name__}) "
                      f"is not a{'n' if kind[0] in 'AEIOU' else ''} {kind}")
    if kind == "Real":
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise bad
        return float(value)
    if kind == "Boolean":
        if not isinstance(value, bool):
            raise bad
        return value
    if kind == "String":
        if not isinstance(value, str):
            raise bad
        return value
    if kind == "Enumeration" and isinstance(value, str):
        items = _enum_items(var)
        if value not in items:
            raise WiringError(f"{where}: {var.name} is an Enumeration without item {value!r}; "
                              f"items: {', '.join(items) or 'none declared'}")
        return items[value]
    if isinstance(value, bool) or not isinstance(value, (int, float)) or float(value) != int(value):
        raise bad
    value = int(value)
    if not INT32[0] <= value <= INT32[1]:
        raise WiringError(f"{where}: {var.name} = {value} is outside the 32-bit Integer range")
    items = _enum_items(var)
    if kind == "Enumeration" and items and value not in items.values():
        raise WiringError(f"{where}: {var.name} = {value} is not a value of its Enumeration "
                          f"({', '.join(f'{n} = {v}' for n, v in items.items())})")
    return value


def check_table_column(var, column, where):
    """Refuse a table column that cannot feed ``var`` unchanged.

    A table holds float64 values. A Real input takes them as they are; an Integer or Enumeration
    input needs integral values within int32, a Boolean input 0 or 1, and both need hold
    interpolation (linear would invent values between rows). String inputs cannot be fed from
    a table.

    Parameters
    ----------
    var : fmpy ScalarVariable
    column : numpy array
        The column's values, every row.
    where : str
        The connection and table, for the message.
    """
    group = group_of(var)
    if group == "real":
        return
    if group == "string":
        raise WiringError(f"{where}: the target is String and a table column is Real; "
                          "give a String input as a parameter instead")
    values = np.asarray(column, dtype=float)
    if group == "bool":
        bad = np.flatnonzero((values != 0.0) & (values != 1.0))
        need = "0 or 1"
    else:
        bad = np.flatnonzero((values != np.round(values)) | (values < INT32[0]) | (values > INT32[1]))
        need = "integral values within int32"
    if bad.size:
        raise WiringError(f"{where}: the target is {var.type}, which needs {need}; row {bad[0] + 1} "
                          f"holds {float(values[bad[0]])!r}")

"""Command-line overrides of a scenario: ``--set plant.K=120``, ``--stop``, ``--step``.

Each value is read as a TOML value (``120``, ``1e-3``, ``true``, ``[0.0, 1.0]``, ``"text"``); a
bare word that is not TOML (``exact``) is taken as a string. The scenario schema then checks the
result like the file itself, so ``--step 1ms`` is refused by name.
"""

import tomllib

from cosim.errors import ScenarioError

__all__ = ["parse_value", "overrides_from"]


def parse_value(text):
    """The TOML value of ``text``, or ``text`` itself when it is not one."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def _dotted(key, components):
    """``plant.K`` -> ``components.plant.parameters.K``; a full dotted key is kept as it is."""
    head, _, rest = key.partition(".")
    if head in components and rest:
        return f"components.{head}.parameters.{rest}"
    return key


def overrides_from(assignments, components, stop=None, step=None):
    """``{dotted key: value}`` from ``KEY=VALUE`` strings and the --stop / --step values.

    Parameters
    ----------
    assignments : list of str
        ``COMPONENT.VARIABLE=VALUE`` (a parameter of that component) or ``TABLE.KEY=VALUE``
        (``simulation.algorithm=jacobi``, ``planner.T=0.8``).
    components : iterable of str
        The scenario's component names.

    Raises
    ------
    ScenarioError
        An assignment without ``=`` or without a key.
    """
    components = set(components)
    out = {}
    for item in assignments or ():
        key, eq, text = item.partition("=")
        if not eq or not key.strip():
            raise ScenarioError(f"--set {item!r}: write KEY=VALUE, e.g. plant.K=120 or simulation.stop=3")
        out[_dotted(key.strip(), components)] = parse_value(text.strip())
    for name, text in (("stop", stop), ("step", step)):
        if text is not None:
            out[f"simulation.{name}"] = parse_value(text)
    return out

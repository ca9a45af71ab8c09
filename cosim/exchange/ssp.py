"""Read SSP 1.0 files: the system of an ``.ssp`` archive, an unpacked SSP folder or a bare ``.ssd``.

What the master can run is read into an :class:`SspSystem`: FMU components with their parameter
bindings (inline or ``.ssv`` files), element-to-element connections, the default experiment, and
the step size from libcosim's annotation (``com.opensimulationplatform``: ``FixedStepAlgorithm
baseStepSize``, per component ``StepSizeHint``). Our own annotation (``org.flexarm.cosim``)
carries what only our master uses: the algorithm, the order, and each component's kind,
tolerance, rate and recorded variables. Everything else the standard allows but the master
cannot do (nested systems, system-level connectors feeding elements, transformations, parameter
mappings) is refused by name, never ignored.
"""

import xml.etree.ElementTree as ET
import zipfile
from dataclasses import dataclass, field
from pathlib import Path, PurePosixPath

from cosim.errors import ExchangeError
from cosim.master.fmu import check_archive

__all__ = ["SspSystem", "SspComponent", "read_ssp", "parse_ssd", "unpack_ssp", "NS", "FA_TYPE", "OSP_TYPE", "FMU_TYPE", "q"]

NS = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
      "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
      "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
      "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations",
      "fa": "urn:flexarm-cosim:ssp-annotations:1"}
OSP_TYPE = "com.opensimulationplatform"
FA_TYPE = "org.flexarm.cosim"
FMU_TYPE = "application/x-fmu-sharedlibrary"
IMPLEMENTATIONS = {"any": "cs", "CoSimulation": "cs", "ModelExchange": "me"}
VALUE_TYPES = {"Real": float, "Integer": int, "Boolean": lambda s: s.strip() in ("true", "1"), "String": str}
for _prefix, _uri in NS.items():
    ET.register_namespace(_prefix, _uri)


def q(prefix, tag):
    """The qualified tag ``{namespace}tag``."""
    return f"{{{NS[prefix]}}}{tag}"


@dataclass
class SspComponent:
    """An FMU element: ``source`` is the FMU's path (relative to the SSP root until unpacked)."""

    name: str
    source: str
    parameters: dict = field(default_factory=dict)
    kind: str = "cs"
    every: int | None = None
    step_hint: float | None = None
    tolerance: float | None = None
    record: list = field(default_factory=list)


@dataclass
class SspSystem:
    """What the master needs from an SSD."""

    name: str
    components: list
    connections: list
    start: float = 0.0
    stop: float | None = None
    step: float | None = None
    algorithm: str = "jacobi"
    order: list | None = None


def _parse(text, origin):
    try:
        return ET.fromstring(text)
    except ET.ParseError as exc:
        raise ExchangeError(f"{origin}: not valid XML ({exc})") from None


def _annotation(node, kind):
    """The single child element of ``node``'s annotation of type ``kind`` (or None)."""
    notes = node.find(q("ssd", "Annotations"))
    for note in (notes if notes is not None else []):
        if note.get("type") == kind:
            return next(iter(note), None)
    return None


def _parameter_set(pset, origin):
    if pset is None or pset.tag != q("ssv", "ParameterSet"):
        raise ExchangeError(f"{origin}: expected an ssv:ParameterSet")
    values = {}
    for param in pset.iter(q("ssv", "Parameter")):
        name = param.get("name")
        for tag, convert in VALUE_TYPES.items():
            node = param.find(q("ssv", tag))
            if node is not None:
                try:
                    values[name] = convert(node.get("value"))
                except (TypeError, ValueError):
                    raise ExchangeError(f"{origin}: parameter '{name}': bad {tag} value "
                                        f"{node.get('value')!r}") from None
                break
        else:
            raise ExchangeError(f"{origin}: parameter '{name}' has no Real, Integer, Boolean or String value")
    return values


def _parameters(comp, read_file, origin):
    values = {}
    bindings = comp.find(q("ssd", "ParameterBindings"))
    for binding in (bindings if bindings is not None else []):
        where = f"{origin}: component '{comp.get('name')}'"
        if binding.get("prefix") or binding.find(q("ssd", "ParameterMapping")) is not None:
            raise ExchangeError(f"{where}: parameter prefixes and mappings are not supported")
        if binding.get("source"):
            text = read_file(binding.get("source"))
            values.update(_parameter_set(_parse(text, binding.get("source")), f"{where}, {binding.get('source')}"))
        else:
            inline = binding.find(q("ssd", "ParameterValues"))
            if inline is not None:
                values.update(_parameter_set(inline.find(q("ssv", "ParameterSet")), where))
    return values


def _component(comp, read_file, origin):
    name = comp.get("name")
    if not comp.get("source"):
        raise ExchangeError(f"{origin}: component '{name}' has no source")
    kind = comp.get("type") or (FMU_TYPE if (comp.get("source") or "").endswith(".fmu") else None)
    if kind != FMU_TYPE:
        raise ExchangeError(f"{origin}: component '{name}' is of type {kind}; only FMUs ({FMU_TYPE}) can run")
    out = SspComponent(name, comp.get("source"), _parameters(comp, read_file, origin))
    implementation = comp.get("implementation", "any")
    if implementation not in IMPLEMENTATIONS:
        raise ExchangeError(f"{origin}: component '{name}': implementation '{implementation}' is not one of "
                            f"{', '.join(IMPLEMENTATIONS)}")
    out.kind = IMPLEMENTATIONS[implementation]
    hint = _annotation(comp, OSP_TYPE)
    if hint is not None and hint.tag == q("osp", "StepSizeHint"):
        out.step_hint = float(hint.get("value"))
    ours = _annotation(comp, FA_TYPE)
    if ours is not None:
        out.kind = ours.get("kind", out.kind)
        out.every = int(ours.get("every", 1))
        out.tolerance = float(ours.get("tolerance")) if ours.get("tolerance") else None
        out.record = [r.get("variable") for r in ours.iter(q("fa", "Record"))]
    return out


def _connections(system, names, origin):
    conns = []
    node = system.find(q("ssd", "Connections"))
    for c in (node if node is not None else []):
        start, end = c.get("startElement"), c.get("endElement")
        text = f"{start or ''}.{c.get('startConnector')} -> {end or ''}.{c.get('endConnector')}"
        if not start or not end:
            raise ExchangeError(f"{origin}: connection {text} starts or ends at the system's own connectors; "
                                "the master runs closed systems only (connect element to element)")
        for elem in (start, end):
            if elem not in names:
                raise ExchangeError(f"{origin}: connection {text} names no component '{elem}'")
        if any(child.tag.endswith("Transformation") for child in c):
            raise ExchangeError(f"{origin}: connection {text}: transformations are not supported")
        conns.append(text)
    return conns


def _experiment(root, system_out):
    exp = root.find(q("ssd", "DefaultExperiment"))
    if exp is None:
        return
    system_out.start = float(exp.get("startTime", 0.0))
    system_out.stop = float(exp.get("stopTime")) if exp.get("stopTime") else None
    algo = _annotation(exp, OSP_TYPE)
    if algo is not None:
        fixed = algo.find(q("osp", "FixedStepAlgorithm"))
        if fixed is not None:
            system_out.step = float(fixed.get("baseStepSize"))
    ours = _annotation(exp, FA_TYPE)
    if ours is not None:
        system_out.algorithm = ours.get("algorithm", system_out.algorithm)
        if ours.get("order"):
            system_out.order = ours.get("order").split()


def parse_ssd(text, read_file, origin):
    """An :class:`SspSystem` from the text of an SSD; ``read_file(relative path) -> bytes``."""
    root = _parse(text, origin)
    if root.tag != q("ssd", "SystemStructureDescription"):
        raise ExchangeError(f"{origin}: the root element is not ssd:SystemStructureDescription (SSP 1.0)")
    if not (root.get("version") or "").startswith("1."):
        raise ExchangeError(f"{origin}: SSD version {root.get('version')!r}; only SSP 1.0 is supported")
    system = root.find(q("ssd", "System"))
    if system is None:
        raise ExchangeError(f"{origin}: no ssd:System element")
    elements = system.find(q("ssd", "Elements"))
    comps = []
    for elem in (elements if elements is not None else []):
        if elem.tag != q("ssd", "Component"):
            raise ExchangeError(f"{origin}: element '{elem.get('name')}' is a {elem.tag.split('}')[-1]}; "
                                "nested systems are not supported")
        comps.append(_component(elem, read_file, origin))
    out = SspSystem(root.get("name") or system.get("name"), comps,
                    _connections(system, {c.name for c in comps}, origin))
    _experiment(root, out)
    return out


def _safe(relative, origin):
    path = PurePosixPath(relative)
    if path.is_absolute() or ".." in path.parts or ":" in relative:
        raise ExchangeError(f"{origin}: '{relative}' is not a path inside the SSP")
    return path


def read_ssp(path):
    """Read the system of an ``.ssp`` archive, an SSP folder or a bare ``.ssd`` file.

    Returns
    -------
    SspSystem
        Component sources are relative to the SSP root.
    """
    path = Path(path)
    if path.is_dir():
        path = path / "SystemStructure.ssd"
    if not path.is_file():
        raise ExchangeError(f"{path} does not exist")
    if path.suffix == ".ssp":
        check_archive(path)
        with zipfile.ZipFile(path) as zf:
            names = set(zf.namelist())

            def read_file(rel):
                name = str(_safe(rel, path))
                if name not in names:
                    raise ExchangeError(f"{path}: '{rel}' is not in the archive")
                return zf.read(name)

            if "SystemStructure.ssd" not in names:
                raise ExchangeError(f"{path}: no SystemStructure.ssd in the archive")
            return parse_ssd(zf.read("SystemStructure.ssd"), read_file, f"{path}:SystemStructure.ssd")

    def read_file(rel):
        target = path.parent / _safe(rel, path)
        if not target.is_file():
            raise ExchangeError(f"{path}: '{rel}' does not exist ({target})")
        return target.read_bytes()

    return parse_ssd(path.read_bytes(), read_file, str(path))


def unpack_ssp(path, folder):
    """The SSP root folder: ``folder`` with the archive extracted into it, or the SSD's own folder."""
    path = Path(path)
    if path.is_dir():
        return path
    if path.suffix != ".ssp":
        return path.parent
    check_archive(path)
    with zipfile.ZipFile(path) as zf:
        zf.extractall(folder)
    return Path(folder)

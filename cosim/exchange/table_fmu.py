"""Tables as FMUs: an FMI 2.0 Co-Simulation FMU whose Real outputs are a table's columns.

One generic C source (``c/table_fmu.c``) serves every table; the FMU carries the table as
``resources/table.csv`` and the interpolation as ``resources/interpolation.txt`` and reads both at
``fmi2Instantiate``. The values follow the master's :class:`~cosim.master.table.TableSource`
operation by operation (hold with its 1e-9 relative time tolerance, linear, first row before the
table, last row held after it), so a plant driven by the table FMU sees the same doubles as one
driven by the master's table. Outputs are Real only.
"""

import functools
import hashlib
import html
import subprocess
import tempfile
import uuid
import zipfile
from pathlib import Path

import numpy as np

from cosim.errors import ExchangeError
from cosim.master.table import INTERPOLATIONS, TableSource
from cosim.traces.io import atomic_path, to_structured, write_csv

__all__ = ["build_table_fmu", "MODEL_IDENTIFIER", "C_SOURCE"]

C_SOURCE = Path(__file__).resolve().parent / "c" / "table_fmu.c"
INCLUDE = Path(__file__).resolve().parents[1] / "compiler" / "c" / "include"
HEADERS = ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h")
MODEL_IDENTIFIER = "cosim_table"
CFLAGS = ["-shared", "-fPIC", "-O2", "-std=c99", "-Wall", "-Wextra", "-fvisibility=hidden",
          "-ffp-contract=off"]


@functools.lru_cache(maxsize=1)
def _binary():
    """The compiled generic table FMU (bytes), built once per process."""
    with tempfile.TemporaryDirectory(prefix="cosim_table_") as tmp:
        out = Path(tmp) / f"{MODEL_IDENTIFIER}.so"
        cmd = ["gcc", *CFLAGS, f"-I{INCLUDE}", str(C_SOURCE), "-o", str(out), "-lm"]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode != 0:
            raise ExchangeError(f"gcc failed ({' '.join(cmd)}):\n{proc.stderr[-4000:]}")
        return out.read_bytes()


def _model_description(name, columns, interpolation, guid, start, stop):
    variability = "discrete" if interpolation == "hold" else "continuous"
    variables = "\n".join(
        f'    <ScalarVariable name="{html.escape(col)}" valueReference="{k}" causality="output" '
        f'variability="{variability}" description="column {k} of the table ({interpolation})">\n'
        f'      <Real/>\n    </ScalarVariable>' for k, col in enumerate(columns, start=1))
    unknowns = "\n".join(f'      <Unknown index="{k}" dependencies=""/>' for k in range(1, len(columns) + 1))
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="{html.escape(name)}" guid="{guid}"
    description="table {html.escape(name)}: {len(columns)} columns, {interpolation} interpolation, last row held"
    generationTool="FlexArm CoSim table-fmu" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="{MODEL_IDENTIFIER}" canHandleVariableCommunicationStepSize="true"
      canInterpolateInputs="false" canBeInstantiatedOnlyOncePerProcess="false"
      canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="false" canSerializeFMUstate="false">
    <SourceFiles>
      <File name="table_fmu.c"/>
    </SourceFiles>
  </CoSimulation>
  <DefaultExperiment startTime="{start!r}" stopTime="{stop!r}"/>
  <ModelVariables>
{variables}
  </ModelVariables>
  <ModelStructure>
    <Outputs>
{unknowns}
    </Outputs>
    <InitialUnknowns>
{unknowns}
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
"""


def _table(table, name):
    """A checked :class:`TableSource` (the master's own checks and messages)."""
    if isinstance(table, np.ndarray):
        return TableSource(name, table, "linear", origin=f"table '{name}'")
    path = Path(table)
    if not path.is_file():
        raise ExchangeError(f"table file {path} does not exist")
    return TableSource(name, path, "linear")


def build_table_fmu(table, out, interpolation="linear", name=None):
    """Write ``out`` (.fmu): an FMI 2.0 Co-Simulation FMU with the table's columns as outputs.

    Parameters
    ----------
    table : path-like or numpy structured array
        CSV with a header (``time`` first) or a structured array with ``time`` first.
    out : path-like
        The FMU to write (through a temporary file renamed into place).
    interpolation : {'linear', 'hold'}
        As the master's table: ``hold`` is the last row at or before t.
    name : str, optional
        Model name (default: the CSV's stem, or ``table``).

    Returns
    -------
    pathlib.Path
        ``out``.

    Examples
    --------
    >>> build_table_fmu("feedforward.csv", "feedforward.fmu", interpolation="hold")  # doctest: +SKIP
    """
    if interpolation not in INTERPOLATIONS:
        raise ExchangeError(f"interpolation '{interpolation}' is not one of {', '.join(INTERPOLATIONS)}")
    name = name or (Path(table).stem if not isinstance(table, np.ndarray) else "table")
    source = _table(table, name)
    if not source.columns:
        raise ExchangeError(f"{source.origin}: the table has no column besides time")
    out = Path(out)
    with tempfile.TemporaryDirectory(prefix="cosim_table_fmu_") as tmp:
        csv = Path(tmp) / "table.csv"
        write_csv(csv, to_structured(["time", *source.columns], [source.time, *source.matrix.T]))
        binary = _binary()
        digest = hashlib.sha256(csv.read_bytes() + interpolation.encode() + binary).hexdigest()
        guid = "{" + str(uuid.UUID(digest[:32])) + "}"
        md = _model_description(name, source.columns, interpolation, guid,
                                float(source.time[0]), float(source.time[-1]))
        with atomic_path(out) as part:
            with zipfile.ZipFile(part, "w", zipfile.ZIP_DEFLATED) as zf:
                zf.writestr("modelDescription.xml", md)
                zf.writestr(f"binaries/linux64/{MODEL_IDENTIFIER}.so", binary)
                zf.write(csv, "resources/table.csv")
                zf.writestr("resources/interpolation.txt", interpolation + "\n")
                zf.write(C_SOURCE, "sources/table_fmu.c")
                for header in HEADERS:
                    zf.write(INCLUDE / header, f"sources/{header}")
    return out

"""Standard tools rebuild our FMUs from <SourceFiles>: fmpy.build.build_platform_binary (CMake)."""

import shutil
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu

__all__ = ["rebuild_and_compare"]

REBUILT = ["FlexArms.ElasticJoint.OneLink", "FlexArms.Control.MotorPD"]


def _input_signal(md, stop_time):
    """A smooth non-zero signal on every input, so that the traces move."""
    names = [v.name for v in md.modelVariables if v.causality == "input"]
    if not names:
        return None
    t = np.linspace(0.0, stop_time, 201)
    dtype = [("time", np.float64)] + [(n, np.float64) for n in names]
    rows = [(ti, *[0.3 + 0.5 * np.sin(2 * np.pi * (k + 1) * ti) for k in range(len(names))]) for ti in t]
    return np.array(rows, dtype=dtype)


def _trace(path, md):
    outputs = [v.name for v in md.modelVariables if v.causality == "output"]
    res = simulate_fmu(str(path), fmi_type="CoSimulation", stop_time=1.0, output_interval=0.01,
                       input=_input_signal(md, 1.0), output=outputs)
    return np.column_stack([res[n] for n in outputs])


def rebuild_and_compare(fmu, work):
    """Rebuild ``fmu`` without its binary, run both for 1 s (CS); the largest relative difference."""
    from fmpy.build import build_platform_binary
    unzipped = Path(work).resolve() / "unzipped"  # fmpy resolves a relative path against its own CMake dir
    with zipfile.ZipFile(fmu) as zf:
        zf.extractall(unzipped)
    shutil.rmtree(unzipped / "binaries")
    (Path(work) / "build").mkdir()
    build_platform_binary(str(unzipped), build_dir=str(Path(work).resolve() / "build"))
    rebuilt = Path(work) / Path(fmu).name
    shutil.make_archive(str(rebuilt.with_suffix("")), "zip", unzipped)
    rebuilt.with_suffix(".zip").rename(rebuilt)
    md = read_model_description(str(fmu))
    a, b = _trace(fmu, md), _trace(rebuilt, md)
    assert np.ptp(a, axis=0).max() > 0, "the trace does not move: nothing is compared"
    return float(np.max(np.abs(a - b) / (1.0 + np.abs(a))))


@pytest.mark.skipif(shutil.which("cmake") is None, reason="cmake is not installed: fmpy cannot rebuild FMUs")
@pytest.mark.parametrize("name", REBUILT)
def test_fmpy_rebuilds_the_fmu_from_its_sources_with_the_same_trace(library_fmus, name, tmp_path):
    # another compiler invocation (CMake's Release flags): same arithmetic up to rounding
    assert rebuild_and_compare(library_fmus[name], tmp_path) <= 1e-12


def main(paths):
    """Rebuild each FMU with fmpy and print the largest relative trace difference and validate_fmu's
    problems: ``python tests/test_fmu_rebuild.py fmus/*.fmu``."""
    import sys
    import tempfile

    from fmpy.validation import validate_fmu
    worst = 0.0
    for path in paths:
        with tempfile.TemporaryDirectory() as work:
            diff = rebuild_and_compare(path, work)
        worst = max(worst, diff)
        print(f"{path}: rebuilt, max relative difference {diff:.3g}, validate_fmu problems {len(validate_fmu(path))}",
              file=sys.stderr, flush=True)
    print(f"worst {worst:.3g} over {len(paths)} FMUs", file=sys.stderr)
    return 0 if worst <= 1e-12 else 1


if __name__ == "__main__":
    import sys
    sys.exit(main(sys.argv[1:]))

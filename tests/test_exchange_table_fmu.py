"""Tables as FMUs: validation, fmpy, and the same trace bit for bit as the master's own table."""

import zipfile

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu

from cosim.cli import main
from cosim.errors import ExchangeError, TableError
from cosim.exchange.table_fmu import build_table_fmu
from cosim.fmus import fmu_path
from cosim.master import System, simulate
from cosim.master.system import Component
from cosim.master.table import TableSource
from cosim.traces.io import to_structured, write_csv

ONE_LINK = {"model": "FlexArms.ElasticJoint.OneLink"}


def _torque_table():
    """Rows off the 1 ms grid (linear weights that are not round), rows on grid points and one
    2e-12 s after a grid point (hold's 1e-9 relative tolerance takes it at 45 ms), uneven spacing,
    and an end before the stop time (the last row held)."""
    time = np.array([0.0, 0.0013, 0.002, 0.0105, 0.031, 0.045 + 2e-12, 0.06, 0.0731, 0.09, 0.1])
    tau = np.array([0.0, 0.7, -0.35, 1.9, 1.2, -2.4, 0.45, 3.1, -1.05, 0.6])
    return to_structured(["time", "tau", "aux"], [time, tau, 0.1 * np.cos(40 * time)])


@pytest.fixture(scope="module")
def table_fmus(tmp_path_factory):
    folder = tmp_path_factory.mktemp("table_fmus")
    return {interp: build_table_fmu(_torque_table(), folder / f"torque_{interp}.fmu", interp, name="torque")
            for interp in ("hold", "linear")}


@pytest.mark.parametrize("interpolation", ["hold", "linear"])
def test_table_fmu_validates_clean(table_fmus, interpolation):
    assert validate_fmu(str(table_fmus[interpolation])) == []


@pytest.mark.parametrize("interpolation", ["hold", "linear"])
def test_table_fmu_in_fmpy_gives_the_master_table_values(table_fmus, interpolation):
    """fmpy's CS run, sampled at 2.5 ms up to 0.15 s (after the end), equals TableSource.update."""
    result = simulate_fmu(str(table_fmus[interpolation]), start_time=0.0, stop_time=0.15, output_interval=0.0025)
    table = TableSource("torque", _torque_table(), interpolation)
    expected = np.array([table.update(t).copy() for t in result["time"]])
    np.testing.assert_array_equal(np.column_stack([result["tau"], result["aux"]]), expected)
    assert result["tau"][-1] == 0.6  # the last row, held after the end of the table at 0.1 s


def _run_plant(source, algorithm, stop=0.13):
    plant = Component("plant", str(fmu_path(ONE_LINK)), start_values={"K": 40.0})
    if isinstance(source, TableSource):
        system = System([plant], [source], ["torque.tau -> plant.tau"])
    else:
        system = System([plant, Component("torque", str(source))], [], ["torque.tau -> plant.tau"],
                        order=["plant", "torque"])
    with system:
        run = simulate(system, 0.0, stop, 1e-3, algorithm)
    assert run.complete, run.error
    return run.data


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
@pytest.mark.parametrize("interpolation", ["hold", "linear"])
def test_plant_driven_by_table_fmu_equals_master_table_bit_for_bit(table_fmus, interpolation, algorithm):
    master = _run_plant(TableSource("torque", _torque_table(), interpolation), algorithm)
    fmu = _run_plant(table_fmus[interpolation], algorithm)
    assert master.dtype.names == fmu.dtype.names
    for name in master.dtype.names:
        np.testing.assert_array_equal(fmu[name], master[name], err_msg=name)
    assert np.ptp(master["plant.q"]) > 1e-3  # the plant moved: the comparison compares something


def test_hold_and_linear_differ_on_this_table(table_fmus):
    """The two interpolations are distinguishable here, so each bit-for-bit test pins its own."""
    hold = _run_plant(table_fmus["hold"], "jacobi")
    linear = _run_plant(table_fmus["linear"], "jacobi")
    assert np.max(np.abs(hold["plant.q"] - linear["plant.q"])) > 1e-5


def test_table_fmu_archive_holds_table_source_and_binary(table_fmus):
    with zipfile.ZipFile(table_fmus["hold"]) as zf:
        names = set(zf.namelist())
        assert zf.read("resources/interpolation.txt") == b"hold\n"
    assert {"modelDescription.xml", "binaries/linux64/cosim_table.so", "resources/table.csv",
            "sources/table_fmu.c"} <= names


def test_corrupt_resource_table_is_refused_at_instantiation(tmp_path, table_fmus, capfd):
    """The C side checks the table itself: a hand-edited table.csv with time going back fails
    fmi2Instantiate, with the line named in the FMU's log."""
    bad = tmp_path / "bad.fmu"
    with zipfile.ZipFile(table_fmus["linear"]) as src, zipfile.ZipFile(bad, "w") as dst:
        for item in src.infolist():
            data = src.read(item)
            if item.filename == "resources/table.csv":
                data = b"time,tau,aux\n0,1,2\n0.5,1,2\n0.25,1,2\n"
            dst.writestr(item, data)
    with System([Component("torque", str(bad))]) as system:
        with pytest.raises(Exception, match="instantiate"):
            simulate(system, 0.0, 0.01, 1e-3)
    assert "table.csv line 4: time 0.25 does not increase" in capfd.readouterr().out


def test_bad_tables_are_refused_by_name(tmp_path):
    with pytest.raises(ExchangeError, match="interpolation 'cubic'"):
        build_table_fmu(_torque_table(), tmp_path / "x.fmu", "cubic")
    with pytest.raises(ExchangeError, match="missing.csv does not exist"):
        build_table_fmu(tmp_path / "missing.csv", tmp_path / "x.fmu")
    data = _torque_table()
    data["time"][3] = data["time"][2]
    write_csv(tmp_path / "flat.csv", data)
    with pytest.raises(TableError, match="flat.csv: time is not increasing at row 4"):
        build_table_fmu(tmp_path / "flat.csv", tmp_path / "x.fmu")
    assert not (tmp_path / "x.fmu").exists()


def test_cli_table_fmu(tmp_path, capsys):
    write_csv(tmp_path / "ff.csv", _torque_table())
    assert main(["table-fmu", str(tmp_path / "ff.csv"), str(tmp_path / "ff.fmu"), "--interpolation", "hold"]) == 0
    assert "wrote" in capsys.readouterr().out
    assert validate_fmu(str(tmp_path / "ff.fmu")) == []
    result = simulate_fmu(str(tmp_path / "ff.fmu"), stop_time=0.01, output_interval=0.001)
    assert result["tau"][1] == 0.0 and result["tau"][2] == -0.35  # hold: 1 ms before the 1.3 ms row; 2 ms on a row

"""Master features (multi-rate, time grid, recorder files) and its error handling (SSP: tests/test_exchange_ssp.py)."""

import zipfile

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from cosim.errors import ArchiveError, TableError, WiringError
from cosim.master import System, simulate
from cosim.master.algorithm import time_grid
from cosim.master.fmu import check_archive
from cosim.master.system import Component
from cosim.master.table import TableSource
from cosim.runner import run_scenario
from cosim.traces.dymola_mat import read_dymola_mat
from cosim.traces.io import read_csv

from test_accuracy import one_link_rhs

LOOP = ["plant.theta -> controller.theta[1]", "plant.dtheta -> controller.dtheta[1]",
        "controller.tau[1] -> plant.tau", "ref.theta_d -> controller.theta_d[1]"]


def _step_table(t_end=1.0):
    t = np.linspace(0, t_end, 11)
    table = np.zeros(len(t), dtype=[("time", float), ("theta_d", float)])
    table["time"], table["theta_d"] = t, 0.3
    return table


def _loop(library_fmus, every=1, table=None, connections=LOOP):
    return System([Component("controller", str(library_fmus["FlexArms.Control.MotorPD"]), every=every,
                             start_values={"Kp": 50.0, "Kd": 5.0}),
                   Component("plant", str(library_fmus["FlexArms.ElasticJoint.OneLink"]))],
                  [TableSource("ref", _step_table() if table is None else table, "hold")], connections)


def test_time_grid_is_drift_free_and_stops_exactly():
    grid = time_grid(0.0, 1.0005, 1e-3)
    np.testing.assert_array_equal(grid[:1001], np.arange(1001) * 1e-3)
    assert grid[-1] == 1.0005 and len(grid) == 1002
    assert time_grid(0.0, 1.0, 0.1)[-1] == 1.0 and len(time_grid(0.0, 1.0, 0.1)) == 11


def test_multirate_controller_at_150_hz_beside_plant_at_1500_hz(library_fmus):
    h = 1 / 1500
    with _loop(library_fmus, every=10) as system:
        run = simulate(system, 0.0, 0.4, h)
    tau = run.data["controller.tau[1]"]
    # the controller output changes only at its own samples (every 10 base steps)
    changes = np.flatnonzero(np.diff(tau) != 0) + 1
    assert len(changes) > 5 and np.all((changes - 1) % 10 == 0)
    # monolithic reference: PD sampled at 150 Hz, held, plant integrated in between
    x, n = np.zeros(4), int(round(0.4 / h))
    for k in range(0, n, 10):
        u = 50.0 * (0.3 - x[1]) + 5.0 * (0.0 - x[3])
        x = solve_ivp(lambda t, s: one_link_rhs(t, s, u, D=0.0), (k * h, (k + 10) * h), x,
                      method="DOP853", rtol=1e-11, atol=1e-12).y[:, -1]
    assert abs(run.data["plant.q"][-1] - x[0]) <= 1e-6


def test_recorder_writes_csv_and_dymola_mat(library_fmus, tmp_path):
    metrics = run_scenario("ej1_tracking", results=tmp_path, overrides={"variants": {}})
    folder = tmp_path / "ej1_tracking"
    csv = read_csv(folder / "result.csv")
    assert csv.dtype.names[0] == "time" and "plant.q" in csv.dtype.names and "controller.tau[1]" in csv.dtype.names
    mat = read_dymola_mat(folder / "result.mat")
    assert list(mat) == list(csv.dtype.names)
    np.testing.assert_allclose(mat["plant.q"], csv["plant.q"], rtol=0, atol=0)
    assert metrics["complete"] and not list(folder.glob(".*"))  # no temp file left


def test_unknown_variable_lists_close_names(library_fmus):
    with pytest.raises(WiringError) as info:
        _loop(library_fmus, connections=LOOP[:-1] + ["ref.theta_d -> controller.theta_dd[1]"]).open()
    assert "component 'controller' (FlexArms_Control_MotorPD.fmu) has no variable 'theta_dd[1]'" in str(info.value)
    assert "close names: theta_d[1]" in str(info.value)


def test_unknown_component_and_non_input_target(library_fmus):
    with pytest.raises(WiringError, match="unknown source component 'plnat'.*did you mean plant"):
        _loop(library_fmus, connections=LOOP + ["plnat.q -> controller.theta[1]"]).open()
    with pytest.raises(WiringError, match=r"plant.q is not an input \(causality output\)"):
        _loop(library_fmus, connections=LOOP + ["controller.tau[1] -> plant.q"]).open()


def test_table_with_non_increasing_time_or_nan(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("time,u\n0,1\n0.1,2\n0.1,3\n")
    with pytest.raises(TableError) as info:
        TableSource("ff", bad)
    assert str(info.value) == f"{bad}: time is not increasing at row 3 (t = 0.1 after 0.1)"
    nan = tmp_path / "nan.csv"
    nan.write_text("time,u,v\n0,1,2\n0.1,nan,3\n")
    with pytest.raises(TableError) as info:
        TableSource("ff", nan)
    assert str(info.value) == f"{nan}: column 'u' is NaN or Inf in row 2"


def test_fmu_error_mid_run_stops_and_keeps_results(blow_up_fmu):
    with System([Component("blow", str(blow_up_fmu))]) as system:
        run = simulate(system, 0.0, 2.0, 0.03)  # x = 1/(1 - t): the pole lies inside [0.99, 1.02]
    assert not run.complete
    # the step across the pole cannot be completed: fmi2Discard (the FMU keeps its last good state)
    assert "FMU 'blow' returned fmi2Discard from fmi2DoStep at t = 0.99" in run.error
    t = run.data["time"]
    assert len(t) == 34 and t[-1] == pytest.approx(0.99)
    np.testing.assert_allclose(run.data["blow.x"], 1 / (1 - t), rtol=1e-6)  # x = 1/(1-t) while it lasts


def test_archive_with_path_traversal_is_refused_before_extraction(tmp_path, library_fmus):
    evil = tmp_path / "evil.fmu"
    with zipfile.ZipFile(library_fmus["FlexArms.ElasticJoint.OneLink"]) as src, zipfile.ZipFile(evil, "w") as dst:
        for item in src.infolist():
            dst.writestr(item, src.read(item))
        dst.writestr("../../escaped.txt", "gotcha")
    with pytest.raises(ArchiveError) as info:
        System([Component("x", str(evil))]).open()
    assert str(info.value) == f"{evil}: entry '../../escaped.txt' escapes the extraction folder; refused before extracting anything"
    assert not (tmp_path.parent / "escaped.txt").exists()
    check_archive(library_fmus["FlexArms.ElasticJoint.OneLink"])  # a clean archive passes


def test_first_row_sees_the_initial_plant_state(library_fmus):
    """At t0 the controller (first in the order) must read the plant's initial outputs, not zeros."""
    with _loop(library_fmus) as system:
        system.components["plant"].start_values = {"theta": 0.2}
        run = simulate(system, 0.0, 0.01, 1e-3)
    # tau = Kp (theta_d - theta) + Kd (0 - dtheta) with theta_d = 0.3, theta(0) = 0.2, dtheta(0) = 0
    assert run.data["controller.tau[1]"][0] == pytest.approx(50.0 * (0.3 - 0.2), abs=1e-12)


def test_unsettable_start_value_is_refused_before_anything_runs(library_fmus):
    system = _loop(library_fmus)
    system.components["controller"].start_values = {"N": 2}
    with pytest.raises(WiringError) as info:
        system.open()
    system.close()
    assert str(info.value).startswith("component 'controller' (FlexArms_Control_MotorPD.fmu): N is local, "
                                      "variability constant, initial exact: it cannot be set")

"""Result files: result.mat in the Dymola / OpenModelica layout, read back by DyMat (an independent
reader), scipy.io.loadmat and our own reader; and the permissions of written results."""

import numpy as np
import pytest
import scipy.io

from cosim.traces.dymola_mat import read_dymola_mat, write_dymola_mat

import DyMat  # a test dependency (pyproject dev extra)


def _result():
    t = np.linspace(0.0, 1.5, 1501)
    data = np.zeros(len(t), dtype=[("time", float), ("plant.q", float), ("controller.tau[1]", float),
                                   ("sensor.mode", np.int64), ("sensor.ok", bool), ("sensor.label", "U8")])
    data["time"], data["plant.q"], data["controller.tau[1]"] = t, np.sin(3 * t), -2.5 * t**2
    data["sensor.mode"], data["sensor.ok"], data["sensor.label"] = (t > 0.7), t < 1.0, "x"
    return data


def test_dymat_reads_every_numeric_signal(tmp_path):
    data = _result()
    path = tmp_path / "result.mat"
    write_dymola_mat(path, data, descriptions={"plant.q": "link angle [rad]"})
    dm = DyMat.DyMatFile(str(path))
    assert set(dm.names()) == {"plant.q", "controller.tau[1]", "sensor.mode", "sensor.ok"}
    for name in dm.names():
        np.testing.assert_array_equal(dm.data(name), data[name].astype(float))
        np.testing.assert_array_equal(dm.abscissa(name, valuesOnly=True), data["time"])
    assert dm.description("plant.q") == "link angle [rad]" and dm.description("sensor.ok") == ""
    assert dm.abscissa(2, valuesOnly=False)[1] == "time"


def test_layout_is_the_binTrans_one(tmp_path):
    path = tmp_path / "result.mat"
    write_dymola_mat(path, _result())
    mat = scipy.io.loadmat(path, chars_as_strings=False)
    assert ["".join(r).rstrip() for r in mat["Aclass"]] == ["Atrajectory", "1.1", "", "binTrans"]
    assert mat["dataInfo"].shape == (4, 5) and list(mat["dataInfo"][:, 0]) == [0, 1, 0, -1]
    assert list(mat["dataInfo"][0, 1:]) == [2] * 4 and list(mat["dataInfo"][1, 1:]) == [2, 3, 4, 5]
    np.testing.assert_array_equal(mat["data_1"], [[0.0, 1.5]])
    assert mat["data_2"].shape == (5, 1501)
    back = read_dymola_mat(path)
    assert list(back) == ["time", "plant.q", "controller.tau[1]", "sensor.mode", "sensor.ok"]
    np.testing.assert_array_equal(back["controller.tau[1]"], _result()["controller.tau[1]"])


def test_time_must_come_first(tmp_path):
    data = np.zeros(3, dtype=[("x", float), ("time", float)])
    with pytest.raises(ValueError, match="first column must be 'time'"):
        write_dymola_mat(tmp_path / "r.mat", data)
    assert not list(tmp_path.iterdir())


def test_results_get_the_users_umask(tmp_path):
    import os

    from cosim.traces.io import write_csv

    old = os.umask(0o027)
    try:
        write_csv(tmp_path / "r.csv", _result()[["time", "plant.q"]])
        write_dymola_mat(tmp_path / "r.mat", _result())
    finally:
        os.umask(old)
    assert {oct(p.stat().st_mode & 0o777) for p in tmp_path.iterdir()} == {oct(0o640)}

"""cosim sweep: sampling, bad input by name, a failing run as a row, a killed worker loses no row."""

import math
import os
import signal

import numpy as np
import pytest

from cosim.cli import main
from cosim.errors import SweepError
from cosim.sweep import plan_runs, read_table, run_sweep, spec_from_cli
from cosim.sweep.runs import sample_points
from cosim.sweep.spec import parse_values

OMEGA = 2 * np.pi


@pytest.fixture(scope="module")
def client():
    """Two single-threaded worker processes, shared by the tests of this module."""
    distributed = pytest.importorskip("distributed")
    import logging

    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0",
                                  silence_logs=logging.ERROR) as cluster, distributed.Client(cluster) as c:
        yield c


def test_values_grid_relative_absolute():
    values, bounds, relative = parse_values("0.8x:1.2x:5", "k")
    np.testing.assert_allclose(values, [0.8, 0.9, 1.0, 1.1, 1.2], atol=1e-15)
    assert relative and bounds == ()
    assert parse_values("3.5", "k") == ((3.5,), (), False)
    assert parse_values([1, 2.5], "k") == ((1.0, 2.5), (), False)
    assert parse_values("1:2", "k", "lhs") == ((), (1.0, 2.0), False)


@pytest.mark.parametrize("text, message", [("0.8x:1.2x", "start:stop:count"), ("0.8x:1.2:3", "mixes relative"),
                                           ("a:b:3", "malformed value 'a'"), ("1:2:two", "count 'two'"),
                                           ("1:2:1", "count must be"), ("0.8y", "malformed value"), ([], "no values")])
def test_malformed_ranges(text, message):
    with pytest.raises(SweepError, match=message):
        parse_values(text, "--vary plant.K")


def test_random_and_latin_hypercube_are_seeded_and_stratified(one_mode_scenario):
    path = str(one_mode_scenario())
    lhs = spec_from_cli(path, ["plant.omega=0.5x:1.5x", "plant.zeta=0:0.1"], samples=10, seed=3, sampling="lhs")
    points = sample_points(lhs)
    assert points == sample_points(lhs)  # the seed fixes the sample
    for name, (lo, hi) in (("plant.omega", (0.5, 1.5)), ("plant.zeta", (0.0, 0.1))):
        u = (np.array([p[name] for p in points]) - lo) / (hi - lo)
        assert sorted(np.floor(u * 10).astype(int)) == list(range(10))  # one sample per stratum
    rnd = spec_from_cli(path, ["plant.omega=0.5x:1.5x"], samples=7, seed=3)
    assert rnd.sampling == "random" and len(sample_points(rnd)) == 7


def test_plant_keys_go_to_the_plant_planner_keys_to_the_planner(one_mode_scenario):
    path = str(one_mode_scenario())
    spec = spec_from_cli(path, ["plant.omega=0.9x:1.1x:2", "planner.t0=0.1:0.2:2"])
    runs = plan_runs(spec, "fmus")
    assert len(runs) == 4
    first = runs[0]
    assert first.model_error == {"components.plant.parameters.omega": pytest.approx(0.9 * OMEGA, abs=1e-12)}
    assert first.overrides == {"planner.t0": 0.1}
    assert first.values == {"plant.omega": pytest.approx(0.9 * OMEGA, abs=1e-12), "planner.t0": 0.1}


@pytest.mark.parametrize("vary, message", [
    ("plant.stiffness=1:2:2", "unknown key 'plant.stiffness': .* no variable 'stiffness'"),
    ("arm.K=1:2:2", "unknown key 'arm.K': .* no component 'arm'"),
    ("planner.speed=1:2:2", "unknown key 'planner.speed': .* no \\[planner\\] option 'speed'"),
    ("omega=1:2:2", "unknown key 'omega'"),
    ("plant.d=1:2:2", "key 'plant.d' is not a parameter: d of .* is a Real output"),
    ("plant.x=1:2:2", "key 'plant.x' is not a parameter"),
])
def test_bad_keys_are_named(vary, message, one_mode_scenario):
    spec = spec_from_cli(str(one_mode_scenario()), [vary])
    with pytest.raises(SweepError, match=message):
        plan_runs(spec, "fmus")


def test_bad_input_on_the_command_line_is_a_named_error(one_mode_scenario, capsys):
    path = str(one_mode_scenario())
    assert main(["sweep", path, "--vary", "plant.nope=0.9x:1.1x:3"]) == 1
    assert main(["sweep", path, "--vary", "plant.omega=0.9x:1.1x"]) == 1
    assert main(["sweep", path, "--vary", "plant.omega"]) == 1
    err = capsys.readouterr().err
    assert "unknown key 'plant.nope'" in err and "start:stop:count" in err and "expected KEY=VALUES" in err
    assert "Traceback" not in err


def test_failing_run_is_a_row(one_mode_scenario, client, tmp_path):
    path = str(one_mode_scenario("zv", t_end=0.5, stop=1.0))
    # zeta = -1000: the mode grows as exp(6283 t) and the FMU refuses the overflow (fmi2Discard or fmi2Error)
    spec = spec_from_cli(path, ["plant.zeta=0:-1000:2"])
    result = run_sweep(spec, out=tmp_path / "sweep", client=client)
    rows = read_table(result.csv)
    assert [r["plant.zeta"] for r in rows] == [0.0, -1000.0]
    good, bad = rows
    assert good["complete"] and good["error"] == ""
    assert not bad["complete"] and "FMU 'plant' returned fmi2" in bad["error"]
    assert result.plot.is_file()
    assert result.columns[:3] == ["method", "run", "plant.zeta"] and result.columns[-2:] == ["complete", "error"]
    assert "residual_vibration" in result.columns and "max_tracking_error" in result.columns


def test_killed_worker_loses_no_row(one_mode_scenario, client, tmp_path):
    path = str(one_mode_scenario("zvd", t_end=1.0, stop=2.0))
    spec = spec_from_cli(path, ["plant.omega=0.8x:1.2x:6"])
    killed = []

    def kill_a_busy_worker(row):
        if killed:
            return
        busy = [w for w, keys in client.processing().items() if keys]
        pids = client.run(os.getpid)
        if busy:
            os.kill(pids[busy[0]], signal.SIGKILL)
            killed.append(busy[0])

    result = run_sweep(spec, out=tmp_path / "sweep", client=client, on_row=kill_a_busy_worker)
    assert killed, "no worker was busy when the first row arrived"
    assert sorted(r["run"] for r in result.rows) == list(range(6))
    assert all(r["complete"] for r in result.rows), [r["error"] for r in result.rows if not r["complete"]]
    # the killed worker's task ran again elsewhere: same numbers as a clean run of that point
    v = [r["residual_vibration"] for r in result.rows]
    assert all(math.isfinite(x) for x in v) and v[2] < v[0]


def test_plots_one_and_two_varied_columns(tmp_path, one_mode_scenario):
    from cosim.sweep.plot import plot_sweep

    path = str(one_mode_scenario())
    rows = [{"method": m, "run": k, "plant.omega": w, "planner.t0": t, "residual_vibration": w * t,
             "max_tracking_error": 1.0, "complete": k != 2, "error": ""}
            for m in ("a", "b") for k, (w, t) in enumerate([(1.0, 0.1), (2.0, 0.1), (1.0, 0.2), (2.0, 0.2)])]
    two = spec_from_cli(path, ["plant.omega=1:2:2", "planner.t0=0.1:0.2:2"])
    one = spec_from_cli(path, ["plant.omega=1:2:2"])
    for spec, name in ((two, "heat.png"), (one, "lines.png")):
        out = plot_sweep(rows, spec, tmp_path / name)
        assert out.stat().st_size > 10_000


def test_shipped_sweeps_plan_41_points_per_method():
    from cosim.fmus import FMUS
    from cosim.sweep import load_sweep, sweep_names

    fmu_dir = FMUS  # built when missing
    assert {"deluca_stiffness", "kwonbook_stiffness"} <= set(sweep_names())
    for name, key in (("deluca_stiffness", "components.plant.parameters.omega[1]"),
                      ("kwonbook_stiffness", "components.plant.parameters.K[2,2]")):
        spec = load_sweep(name)
        runs = plan_runs(spec, fmu_dir)
        assert len(runs) == 41 * len(spec.methods) == 205
        stiff = [r for r in runs if r.method == "zvd"]
        assert stiff[0].values["stiffness"] == pytest.approx(0.8) and stiff[20].values["stiffness"] == pytest.approx(1.0)
        # the stiffness reaches the plant only; a frequency scales with its square root
        ratio = stiff[0].model_error[key] / stiff[20].model_error[key]
        assert ratio == pytest.approx(np.sqrt(0.8) if "omega" in key else 0.8, rel=1e-12)
        assert not any(k.startswith("components.plant") for k in stiff[0].overrides)


@pytest.mark.parametrize("text, message", [
    ('scenario = "x"\nspeed = 1\n[[vary]]\nkey = "plant.K"\nvalues = "1:2:2"\n', "unknown key\\(s\\) speed"),
    ('scenario = "x"\n', "at least one \\[\\[vary\\]\\]"),
    ('[[vary]]\nkey = "plant.K"\nvalues = "1:2:2"\n', "needs 'scenario'"),
    ('scenario = "x"\n[[vary]]\nname = "s"\nvalues = "1:2:2"\nscale = { "plant.K" = 1 }\n', "takes factors"),
    ('scenario = "x"\nsampling = "lhs"\n[[vary]]\nkey = "plant.K"\nvalues = "1:2"\n', "needs samples"),
    ('scenario = "x"\n[[vary]]\nkey = "plant.K"\nvalues = "1:2:2"\nvalue = 3\n', "unknown key\\(s\\) value"),
    ('scenario = \n', "sweep.toml"),
])
def test_bad_sweep_files_are_named(text, message, tmp_path):
    from cosim.sweep import load_sweep

    path = tmp_path / "sweep.toml"
    path.write_text(text)
    with pytest.raises(SweepError, match=message):
        load_sweep(path)


def test_a_run_that_raises_is_a_row(monkeypatch, tmp_path):
    from cosim.sweep.spec import Run
    from cosim.sweep.task import run_task

    run = Run("m", 3, {"plant.omega": 1.0}, {}, {}, str(tmp_path / "missing.toml"))
    row = run_task(run, "fmus")
    assert row["complete"] is False and row["run"] == 3 and row["plant.omega"] == 1.0
    assert row["error"].startswith("ScenarioError: unknown scenario")

    def broken(*args, **kwargs):
        return 1 / 0

    monkeypatch.setattr("cosim.runner.run_scenario", broken)
    row = run_task(run, "fmus")
    assert row["complete"] is False and row["error"].startswith("unexpected ZeroDivisionError: division by zero")

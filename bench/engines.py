"""Issue 14's figures, side by side in one run: per scenario, the bare C loop over the same FMUs,
the native engine, the Python engine and fmpy.simulate_fmu on the plant alone; then a 1e7-step
run with bounded memory.

Times: the bare loop and both engines are timed over the stepping loop alone (after the FMUs are
instantiated and initialised: the bare loop's own clock, the engines' ``loop_time_s``), best of
``repeat``; the native engine's time includes building its configuration. fmpy.simulate_fmu is
timed whole (it extracts, instantiates and steps the plant fed by the planner's table), as is
``simulate()`` of the native engine for the fmpy ratio (instantiation and initialisation
included; the FMUs are extracted before, in ``System.open``).
"""

import resource
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent

__all__ = ["engines_side_by_side", "long_run_memory"]

PLANT_ALONE = {"ej1_tracking": ("tau_d[1]", "tau"), "kb_inverse_joint_pd": ("tau_d[1]", "tau")}


def _runs(scenario, table, engine, repeat):
    from cosim.fmus import FMUS
    from cosim.master import simulate
    from cosim.runner import _system

    sim, runs = scenario["simulation"], []
    for _ in range(repeat):
        with _system(scenario, table, FMUS) as system:
            runs.append(simulate(system, sim.get("start", 0.0), sim["stop"], sim["step"], progress=False,
                                 engine=engine))
    return runs


def _fmpy_plant_alone(scenario, table, repeat):
    from fmpy import simulate_fmu

    from cosim.fmus import FMUS, fmu_path
    from cosim.traces.io import to_structured

    column, var = PLANT_ALONE[scenario.name]
    sim, plant = scenario["simulation"], scenario["components"]["plant"]
    inp = to_structured(["time", var], [table["time"], table[column]])
    path = str(fmu_path(plant, FMUS))

    def once():
        start = time.perf_counter()
        simulate_fmu(path, fmi_type="CoSimulation", stop_time=sim["stop"], step_size=sim["step"],
                     output_interval=sim["step"], input=inp, start_values=dict(plant.get("parameters", {})))
        return time.perf_counter() - start

    return min(once() for _ in range(repeat))


def engines_side_by_side(name, repeat=5):
    """Print the four times of one scenario and the ratios native / bare and fmpy / native."""
    import numpy as np
    from bare_loop import bare_loop

    from cosim.fmus import FMUS
    from cosim.runner import _system, plan_run
    from cosim.scenario import load_scenario

    scenario, table = plan_run(load_scenario(name))
    sim = scenario["simulation"]
    steps = int(round((sim["stop"] - sim.get("start", 0.0)) / sim["step"]))
    with _system(scenario, table, FMUS) as system:
        every = {n: c.every for n, c in system.components.items()}
        t_bare, finals = bare_loop(system, table, steps, sim["step"], repeat=2 * repeat)
    native, python = _runs(scenario, table, "native", repeat), _runs(scenario, table, "python", repeat)
    assert native[0].engine == "native", native[0].engine_note
    same = all(np.array_equal(native[0].data[c], python[0].data[c]) for c in native[0].data.dtype.names)
    t_nat, t_py = min(r.loop_time_s for r in native), min(r.loop_time_s for r in python)
    t_nat_whole = min(r.wall_time_s for r in native)
    t_fmpy = _fmpy_plant_alone(scenario, table, repeat)
    worst = max(abs(native[0].data[k][-1] - v) for k, v in finals.items())
    us = 1e6 / steps
    print(f"\nengines, {name}: {steps} base steps of {sim['step'] * 1e3:.4g} ms, every = {every}")
    print(f"  bare C loop, same FMUs and order: {t_bare * 1e3:8.3f} ms ({t_bare * us:6.2f} us/step, "
          f"best of {2 * repeat})")
    print(f"  native engine (stepping loop):    {t_nat * 1e3:8.3f} ms ({t_nat * us:6.2f} us/step, best of {repeat})")
    print(f"  native engine (whole simulate()): {t_nat_whole * 1e3:8.3f} ms")
    print(f"  Python engine (stepping loop):    {t_py * 1e3:8.3f} ms ({t_py * us:6.2f} us/step, best of {repeat})")
    print(f"  fmpy.simulate_fmu, plant + table: {t_fmpy * 1e3:8.3f} ms (whole call, best of {repeat})")
    print(f"  native / bare = {t_nat / t_bare:.2f} (goal <= 3.0); python / native = {t_py / t_nat:.1f}; "
          f"fmpy / native = {t_fmpy / t_nat:.1f} (stepping loop), {t_fmpy / t_nat_whole:.1f} (whole "
          "simulate()) (goal >= 10)")
    print(f"  native and Python traces bit for bit: {same}; bare loop's final outputs within {worst:.1e} "
          "of the engines' (its table is indexed per base step)")


LONG_RUN = """
import resource, sys, tempfile, time
import numpy as np
from cosim.master import System, simulate
from cosim.master.system import Component
from cosim.master.table import TableSource
from cosim.fmus import fmu_path
from cosim.traces.io import to_structured
from cosim.traces.stream import ResultFiles

steps, h = int(sys.argv[1]), 1e-5
t = np.linspace(0.0, steps * h, 1001)
drive = to_structured(["time", "tau"], [t, 2.0 * np.sin(t)])
plant = str(fmu_path({"model": "FlexArms.ElasticJoint.OneLink"}))
with tempfile.TemporaryDirectory() as folder:
    files = ResultFiles(folder)
    with System([Component("plant", plant)], [TableSource("drive", drive, "linear")],
                ["drive.tau -> plant.tau"]) as system:
        run = simulate(system, 0.0, steps * h, h, progress=False, output_interval=100, sink=files)
    files.commit()
    size = sum(p.stat().st_size for p in __import__("pathlib").Path(folder).iterdir())
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
print(run.engine, run.complete, run.steps, run.rows, f"{run.loop_time_s:.3f}", f"{peak:.1f}", size)
"""


def long_run_memory(steps=(10**6, 10**7)):
    """Peak RSS of OneLink runs at 1e-5 s steps, output_interval 100, results streamed to files;
    each in its own process, so the peak is that run's (resource.getrusage, ru_maxrss)."""
    print("\nbounded memory: OneLink fed a linear table, 1e-5 s steps, output_interval = 100, "
          "result.csv + result.mat streamed (own process each, resource.getrusage)")
    for n in steps:
        out = subprocess.run([sys.executable, "-c", LONG_RUN, str(n)], check=True, capture_output=True,
                             text=True, cwd=HERE.parent).stdout.split()
        engine, complete, done, rows, loop, peak, size = out
        print(f"  {n:>9d} steps ({engine}, complete {complete}): {int(rows)} rows, {int(size) / 2**20:.1f} MiB of "
              f"files, stepping loop {float(loop):.2f} s ({float(loop) / n * 1e6:.2f} us/step), peak RSS "
              f"{float(peak):.1f} MB (goal < 300 MB)")


if __name__ == "__main__":
    sys.path.insert(0, str(HERE))
    for scenario in ("ej1_tracking", "kb_inverse_joint_pd"):
        engines_side_by_side(scenario)
    long_run_memory()
    print(f"(this process: peak RSS {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MB)")

"""``make bench``: every figure measured side by side in this one run.

1. Build time of each FMU, stage by stage: front end (parse + flatten), causalization, and the
   whole build (CasADi code generation, gcc, zip).
2. Compiler scaling on a synthetic n-link arm (``bench/scaling.py``): build time and step cost
   for n = 4, 8, 16, 24 and the growth exponent of the build time.
3. Master overhead: wall time of the ej1_tracking closed loop (plant + controller + table, 1.5 s
   at 1 ms) divided by fmpy.simulate_fmu's wall time for the same plant FMU alone over the same
   horizon and step, driven by an input table (goal: at most 2.0). Best of 5 runs each.
4. The same closed loop in a bare C loop over the same FMUs (``bare_loop.c``): the floor for the
   master's per-step cost.
4. The stable inversions (bench/flexible_inversion.py) and the FLEXARM end-effector inversion at
   N = 4 000 and 64 000 (bench/end_effector.py).
"""

import os
import tempfile
import time

from cosim.compiler import build, default_models
from cosim.compiler.causalize import causalize
from cosim.compiler.frontend import flatten_class
from cosim.compiler.library import parse_library
from cosim.fmus import FMUS


def _cpu():
    """CPU time of this process and its finished children (gcc)."""
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def _timed(fun, *args, **kwargs):
    start = time.perf_counter()
    result = fun(*args, **kwargs)
    return result, time.perf_counter() - start


def main():
    tree, t_parse = _timed(parse_library)
    print(f"parse library: {t_parse:.3f} s")
    print(f"{'model':45s} {'flatten s':>10s} {'causalize s':>12s} {'build s':>9s} {'build CPU s':>12s} "
          f"{'build/flatten':>14s}  (goal: build < 2 s)")
    with tempfile.TemporaryDirectory() as out:
        for name in default_models():
            flat, t_flat = _timed(flatten_class, tree, name)
            _, t_caus = _timed(causalize, flat)
            cpu = _cpu()
            _, t_build = _timed(build, [name], out_dir=out)
            cpu = _cpu() - cpu
            print(f"{name:45s} {t_flat:10.3f} {t_caus:12.3f} {t_build:9.3f} {cpu:12.3f} {t_build / t_flat:14.1f}")


def _best(fun, repeat=5):
    return min(_timed(fun)[1] for _ in range(repeat))


def master_overhead():
    import numpy as np
    from fmpy import simulate_fmu

    from cosim.master import simulate
    from cosim.runner import _system, plan_scenario
    from cosim.scenario import load_scenario

    scenario = load_scenario("ej1_tracking")
    table = plan_scenario(scenario)
    sim = scenario["simulation"]
    system = _system(scenario, table, FMUS)
    plant = system.components["plant"].path

    def closed_loop():
        with _system(scenario, table, FMUS) as sys_:
            simulate(sys_, 0.0, sim["stop"], sim["step"], progress=False)

    inp = np.zeros(len(table), dtype=[("time", float), ("tau", float)])
    inp["time"], inp["tau"] = table["time"], table["tau_d[1]"]

    def plant_alone():
        simulate_fmu(plant, fmi_type="CoSimulation", stop_time=sim["stop"], step_size=sim["step"],
                     output_interval=sim["step"], input=inp, start_values={"D": 0.0})

    t_master, t_fmpy = _best(closed_loop), _best(plant_alone)
    print(f"\nmaster overhead (ej1_tracking, {sim['stop']} s at {sim['step'] * 1e3:g} ms, best of 5):")
    print(f"  master, plant + controller + table: {t_master:.4f} s")
    print(f"  fmpy.simulate_fmu, plant + table:   {t_fmpy:.4f} s")
    print(f"  ratio master / fmpy: {t_master / t_fmpy:.2f} (goal <= 2.0)")


def bare_loop_against_master(name="ej1_tracking"):
    """The master's closed loop against the same FMUs in a bare C loop (the issue-14 floor)."""
    from bare_loop import bare_loop

    from cosim.master import simulate
    from cosim.runner import _system, plan_scenario
    from cosim.scenario import load_scenario

    scenario = load_scenario(name)
    table = plan_scenario(scenario)
    sim = scenario["simulation"]
    steps = int(round((sim["stop"] - sim.get("start", 0.0)) / sim["step"]))
    with _system(scenario, table, FMUS) as system:
        t_bare, finals = bare_loop(system, table, steps, sim["step"], repeat=10)
    runs = []
    for _ in range(5):
        with _system(scenario, table, FMUS) as system:
            runs.append(simulate(system, sim.get("start", 0.0), sim["stop"], sim["step"], progress=False))
    t_master = min(r.wall_time_s for r in runs)
    worst = max(abs(runs[0].data[k][-1] - v) for k, v in finals.items())
    print(f"\nbare C loop (issue 14's floor), {name}, {steps} steps:")
    print(f"  bare C loop, same FMUs and order: {t_bare * 1e3:.3f} ms ({t_bare / steps * 1e6:.2f} us/step, best of 10)")
    print(f"  master (Python engine):           {t_master * 1e3:.3f} ms ({t_master / steps * 1e6:.2f} us/step, best of 5)")
    print(f"  ratio master / bare C loop: {t_master / t_bare:.1f}; final outputs agree to {worst:.1e}")


if __name__ == "__main__":
    import end_effector
    import flexible_inversion
    import scaling

    main()
    scaling.main()
    master_overhead()
    bare_loop_against_master()
    print()
    flexible_inversion.main()
    print()
    end_effector.main()

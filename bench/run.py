"""``make bench``: every figure measured side by side in this one run.

1. Build time of each library model (``bench/build_times.py``), stage by stage: front end
   (flatten), causalization, and the whole build (CasADi code generation, gcc, zip), best of 3,
   wall and CPU, against the 2 s goal; then all models built in sequence.
2. Compiler scaling on a synthetic n-link arm (``bench/scaling.py``): build time and step cost
   for n = 4, 8, 16, 24 and the growth exponent of the build time.
3. Master overhead: wall time of the ej1_tracking closed loop (plant + controller + table, 1.5 s
   at 1 ms) divided by fmpy.simulate_fmu's wall time for the same plant FMU alone over the same
   horizon and step, driven by an input table (goal: at most 2.0). Best of 5 runs each.
4. Issue 14 (``engines.py``): on ej1_tracking and kb_inverse_joint_pd (multi-rate), the bare C
   loop over the same FMUs (``bare_loop.c``, the floor), the native engine, the Python engine and
   fmpy.simulate_fmu side by side, with native / bare (goal <= 3.0) and fmpy / native (goal >= 10);
   then the peak RSS of 1e6- and 1e7-step OneLink runs (1e-5 s, output_interval 100, goal < 300 MB).
5. The stable inversions (bench/flexible_inversion.py) and the FLEXARM end-effector inversion at
   N = 4 000 and 64 000 (bench/end_effector.py).
5. Sweep scaling on dask.distributed (bench/sweep_scaling.py): 1 against 2 workers, cost per run.
"""

from cosim.fmus import FMUS
from timing import best_time


def master_overhead():
    from fmpy import simulate_fmu

    from cosim.master import simulate
    from cosim.runner import _system, plan_run
    from cosim.scenario import load_scenario
    from cosim.traces.io import to_structured

    scenario, table = plan_run(load_scenario("ej1_tracking"))
    sim = scenario["simulation"]
    system = _system(scenario, table, FMUS)
    plant = system.components["plant"].path

    def closed_loop():
        with _system(scenario, table, FMUS) as sys_:
            simulate(sys_, 0.0, sim["stop"], sim["step"], progress=False)

    inp = to_structured(["time", "tau"], [table["time"], table["tau_d[1]"]])

    def plant_alone():
        simulate_fmu(plant, fmi_type="CoSimulation", stop_time=sim["stop"], step_size=sim["step"],
                     output_interval=sim["step"], input=inp, start_values={"D": 0.0})

    t_master, t_fmpy = best_time(closed_loop), best_time(plant_alone)
    print(f"\nmaster overhead (ej1_tracking, {sim['stop']} s at {sim['step'] * 1e3:g} ms, best of 5):")
    print(f"  master (default engine, System.open included), plant + controller + table: {t_master:.4f} s")
    print(f"  fmpy.simulate_fmu, plant + table:   {t_fmpy:.4f} s")
    print(f"  ratio master / fmpy: {t_master / t_fmpy:.2f} (goal <= 2.0)")


def bare_loop_against_master(name="ej1_tracking"):
    """The bare C loop, both engines and fmpy on one scenario (see engines.py)."""
    from engines import engines_side_by_side

    engines_side_by_side(name)


if __name__ == "__main__":
    import build_times
    import end_effector
    import flexible_inversion
    import scaling
    import sweep_scaling

    build_times.main()
    scaling.main()
    master_overhead()
    from engines import engines_side_by_side, long_run_memory

    for scenario in ("ej1_tracking", "kb_inverse_joint_pd"):
        engines_side_by_side(scenario)
    long_run_memory()
    print()
    flexible_inversion.main()
    print()
    end_effector.main()
    print()
    sweep_scaling.main()

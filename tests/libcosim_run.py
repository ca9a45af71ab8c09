"""Test helpers: run an SSP in libcosim (libcosimpy) and record Real variables after every step;
libcosim's fixed-step exchange rule written out on fmpy, to check what libcosim does."""

import numpy as np

__all__ = ["run_libcosim", "run_lcm_jacobi"]


def run_libcosim(ssp_path, signals, steps):
    """Run ``steps`` base steps of the SSP's own fixed-step algorithm in libcosim.

    Parameters
    ----------
    ssp_path : path-like
        .ssp archive or unpacked folder.
    signals : list of str
        ``component.variable`` names to record.
    steps : int

    Returns
    -------
    (float, numpy.ndarray)
        libcosim's time at the end (s, from its integer nanoseconds), and the values after each
        step, one row per step.
    """
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.ERROR)
    execution = CosimExecution.from_ssp_file(str(ssp_path))
    observer = CosimObserver.create_time_series(buffer_size=steps + 10)
    first = CosimObserver.create_last_value()
    execution.add_observer(observer)
    execution.add_observer(first)
    index = {s.name.decode(): s.index for s in execution.slave_infos()}
    refs = []
    for sig in signals:
        comp, _, var = sig.partition(".")
        names = {v.name.decode(): v.reference for v in execution.slave_variables(index[comp])}
        refs.append((index[comp], names[var]))
        observer.start_time_series(index[comp], names[var], CosimVariableType.REAL)
    rows = np.zeros((steps, len(signals)))
    if not execution.step(1):
        raise RuntimeError("libcosim failed in its first step")
    rows[:] = [first.last_real_values(slave, [ref])[0] for slave, ref in refs]  # after step 1
    if steps > 1 and not execution.step(steps - 1):
        raise RuntimeError(f"libcosim failed within {steps} steps")
    for i, (slave, ref) in enumerate(refs):
        # a slower component is sampled when its own step ends: hold its value in between
        _, numbers, samples = observer.time_series_real_samples(slave, ref, from_step=1, sample_count=steps)
        for n, value in zip(numbers, samples):
            rows[n - 1:, i] = value
    return execution.status().current_time * 1e-9, rows


def run_lcm_jacobi(ssp_path, signals, steps, h, folder):
    """libcosim's fixed-step algorithm written out on fmpy, independent of libcosim and of our
    master: component i steps every d_i base steps (d_i from its StepSizeHint), and a connection
    from a to b passes its value only when the step counter is a multiple of lcm(d_a, d_b), after
    the steps, from the outputs as they were after the steps; before the first step,
    n_components rounds of transfers in initialization mode. A component's recorded outputs
    change when its own step ends (libcosim's observers see them then).

    Returns values after every step, as :func:`run_libcosim`.
    """
    import math
    import zipfile

    from fmpy import read_model_description
    from fmpy.fmi2 import FMU2Slave

    from cosim.exchange.ssp import read_ssp

    ssp = read_ssp(ssp_path)
    with zipfile.ZipFile(ssp_path) as zf:
        zf.extractall(folder)
    fmus, refs, every = {}, {}, {}
    for comp in ssp.components:
        unzip = f"{folder}/{comp.name}"
        with zipfile.ZipFile(f"{folder}/{comp.source}") as zf:
            zf.extractall(unzip)
        md = read_model_description(unzip)
        refs[comp.name] = {v.name: v.valueReference for v in md.modelVariables}
        fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzip, modelIdentifier=md.coSimulation.modelIdentifier,
                        instanceName=comp.name)
        fmu.instantiate()
        fmu.setupExperiment(startTime=ssp.start)
        for name, value in comp.parameters.items():
            fmu.setReal([refs[comp.name][name]], [float(value)])
        fmu.enterInitializationMode()
        fmus[comp.name] = fmu
        every[comp.name] = round(comp.step_hint / h) if comp.step_hint else 1
    links = []
    for text in ssp.connections:
        (a, va), (b, vb) = (side.strip().split(".", 1) for side in text.split("->"))
        links.append((a, refs[a][va], b, refs[b][vb], math.lcm(every[a], every[b])))

    def transfer(counter):
        """Outputs are read after the steps, before any input changes (libcosim caches them)."""
        values = [fmus[a].getReal([ra]) for a, ra, _, _, _ in links]
        for (a, ra, b, rb, period), value in zip(links, values):
            if counter % period == 0:
                fmus[b].setReal([rb], value)

    for _ in range(len(fmus)):
        transfer(0)
    for fmu in fmus.values():
        fmu.exitInitializationMode()
    transfer(0)
    rows, last = np.zeros((steps, len(signals))), np.zeros(len(signals))
    for i, sig in enumerate(signals):
        comp, _, var = sig.partition(".")
        last[i] = fmus[comp].getReal([refs[comp][var]])[0]
    for k in range(steps):
        for name, fmu in fmus.items():
            if k % every[name] == 0:
                fmu.doStep(ssp.start + k * h, every[name] * h)
        for i, sig in enumerate(signals):
            comp, _, var = sig.partition(".")
            if (k + 1) % every[comp] == 0:  # a slower component's outputs show when its step ends
                last[i] = fmus[comp].getReal([refs[comp][var]])[0]
        rows[k] = last
        transfer(k + 1)
    for fmu in fmus.values():
        fmu.terminate()
        fmu.freeInstance()
    return rows

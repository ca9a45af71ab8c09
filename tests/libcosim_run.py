"""Run an SSP in libcosim (libcosimpy) and record chosen Real variables after every step (test helper)."""

import numpy as np

__all__ = ["run_libcosim"]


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
    (numpy.ndarray, numpy.ndarray)
        Times (s, from libcosim's integer nanoseconds) and values, one row per step, after each step.
    """
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.ERROR)
    execution = CosimExecution.from_ssp_file(str(ssp_path))
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    index = {s.name.decode(): s.index for s in execution.slave_infos()}
    refs = {}
    for sig in signals:
        comp, _, var = sig.partition(".")
        names = {v.name.decode(): v.reference for v in execution.slave_variables(index[comp])}
        refs.setdefault(comp, []).append((sig, names[var]))
    times, rows = np.zeros(steps), np.zeros((steps, len(signals)))
    col = {sig: i for i, sig in enumerate(signals)}
    for k in range(steps):
        if not execution.step(1):
            raise RuntimeError(f"libcosim step {k} failed")
        times[k] = execution.status().current_time * 1e-9
        for comp, pairs in refs.items():
            values = observer.last_real_values(index[comp], [r for _, r in pairs])
            for (sig, _), v in zip(pairs, values):
                rows[k, col[sig]] = v
    return times, rows

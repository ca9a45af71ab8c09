"""Where a component's FMU lives: a path given by the scenario, or the Modelica class built into
``fmus/`` on first use. Sits below the master's users (runner, planners, exchange), so none of
them has to import another for it."""

from pathlib import Path

from cosim.errors import ScenarioError

__all__ = ["fmu_path", "REPO", "FMUS"]

REPO = Path(__file__).resolve().parents[1]
FMUS = REPO / "fmus"


def fmu_path(settings, fmu_dir=FMUS):
    """The FMU of a component: ``fmu`` (a path) or ``model`` (built into ``fmu_dir`` when missing).

    Parameters
    ----------
    settings : dict
        The component's scenario table (``fmu`` or ``model``).
    fmu_dir : path-like
        Folder of the built FMUs (default ``fmus/`` of the repository).

    Returns
    -------
    pathlib.Path
    """
    if "fmu" in settings:
        path = Path(settings["fmu"])
        return path if path.is_absolute() else REPO / path
    if "model" not in settings:
        raise ScenarioError("a component needs 'model' (a Modelica class) or 'fmu' (a path)")
    path = Path(fmu_dir) / (settings["model"].replace(".", "_") + ".fmu")
    if not path.is_file():
        from cosim.compiler import build

        build([settings["model"]], out_dir=fmu_dir)
    return path

"""Where a scenario's files go: its project.

The project of a scenario is the folder holding the scenario file, and results, references and
FMUs are kept there: ``<folder>/results/<stem>/``, ``<folder>/references/<stem>.csv``,
``<folder>/fmus/``. Its Modelica classes are the folder's own ``*.mo`` files and package folders
(a folder with a ``package.mo``), searched before ``--library``, MODELICAPATH and the shipped
library. The scenarios shipped in the package (``cosim/scenarios/``) belong to the repository:
``results/``, ``tests/reference/`` and ``fmus/`` of it. So a copy of a shipped scenario in another
folder never touches the shipped results or references.
"""

from dataclasses import dataclass
from pathlib import Path

from cosim.scenario import REPO, SCENARIO_DIR

__all__ = ["Project", "project_of", "project_roots", "REPOSITORY"]


@dataclass(frozen=True)
class Project:
    """The folders of a project.

    Attributes
    ----------
    folder : Path
    results : Path
        ``results/<scenario stem>/`` per scenario.
    references : Path
        ``<scenario stem>.csv`` per scenario, written by ``cosim bless`` only.
    fmus : Path
        FMUs built from Modelica classes.
    library : tuple of Path
        The project's own Modelica files and package folders.
    """

    folder: Path
    results: Path
    references: Path
    fmus: Path
    library: tuple = ()


REPOSITORY = Project(REPO, REPO / "results", REPO / "tests" / "reference", REPO / "fmus")


def project_roots(folder):
    """The ``*.mo`` files and package folders (holding ``package.mo``) directly in ``folder``."""
    folder = Path(folder)
    files = sorted(p for p in folder.glob("*.mo") if p.is_file())
    packages = sorted(p for p in folder.iterdir() if (p / "package.mo").is_file()) if folder.is_dir() else []
    return tuple(files + packages)


def project_of(scenario_path):
    """The project of the scenario file ``scenario_path`` (see the module docstring)."""
    folder = Path(scenario_path).resolve().parent
    if folder == SCENARIO_DIR.resolve():
        return REPOSITORY
    return Project(folder, folder / "results", folder / "references", folder / "fmus", project_roots(folder))

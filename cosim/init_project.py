"""``cosim init DIR``: a small working project of one's own (a model, a scenario, a README)."""

import shutil
from pathlib import Path

from cosim.errors import CosimError

__all__ = ["init_project", "TEMPLATES"]

TEMPLATES = Path(__file__).resolve().parent / "templates"


def init_project(folder):
    """Write the example project into ``folder`` (created when missing); nothing is overwritten.

    Returns
    -------
    list of pathlib.Path
        The files written.

    Raises
    ------
    CosimError
        A file of the example already exists there (named; nothing written).
    """
    folder = Path(folder)
    sources = sorted(p for p in TEMPLATES.iterdir() if p.is_file())
    existing = [str(folder / p.name) for p in sources if (folder / p.name).exists()]
    if existing:
        raise CosimError(f"{', '.join(existing)} already exist(s): nothing written (choose an empty folder)")
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for source in sources:
        shutil.copyfile(source, folder / source.name)
        written.append(folder / source.name)
    return written

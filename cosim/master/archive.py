"""What is checked on an FMU archive before anything is extracted or loaded: safe entries, FMI 2.0,
the interface asked for, a linux64 binary."""

import zipfile
import xml.etree.ElementTree as ET
from pathlib import Path, PurePosixPath

from cosim.errors import ArchiveError, UnsupportedFmuError

__all__ = ["check_archive", "check_runnable", "PLATFORM"]

PLATFORM = "linux64"
_INTERFACES = {"cs": ("CoSimulation", "Co-Simulation"), "me": ("ModelExchange", "Model Exchange")}


def check_archive(path):
    """Refuse an FMU whose zip entries would land outside the extraction folder.

    Returns
    -------
    list of str
        The archive's entry names.

    Raises
    ------
    ArchiveError
        Naming the archive and the first offending entry; nothing is extracted.
    """
    try:
        with zipfile.ZipFile(path) as zf:
            names = zf.namelist()
    except (zipfile.BadZipFile, FileNotFoundError, IsADirectoryError) as exc:
        raise ArchiveError(f"{path}: not a readable FMU archive ({exc})") from None
    for name in names:
        parts = PurePosixPath(name.replace("\\", "/")).parts
        if name.startswith(("/", "\\")) or ".." in parts or (parts and ":" in parts[0]):
            raise ArchiveError(f"{path}: entry '{name}' escapes the extraction folder; "
                               "refused before extracting anything")
    return names


def check_runnable(path, kind):
    """Refuse, with the reason, an FMU the master cannot run as ``kind`` ('cs' or 'me').

    Returns
    -------
    str
        The modelIdentifier of the interface.

    Raises
    ------
    ArchiveError
        Unsafe or unreadable archive, no or malformed modelDescription.xml.
    UnsupportedFmuError
        Not FMI 2.0 (1.0 and 3.0 are named), the interface not provided, no linux64 binary.
    """
    names = check_archive(path)
    where = Path(path).name
    if "modelDescription.xml" not in names:
        raise ArchiveError(f"{path}: no modelDescription.xml in the archive")
    with zipfile.ZipFile(path) as zf:
        text = zf.read("modelDescription.xml")
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise ArchiveError(f"{path}: modelDescription.xml is not valid XML ({exc})") from None
    version = root.get("fmiVersion", "?")
    if version != "2.0":
        raise UnsupportedFmuError(f"{where}: fmiVersion {version}; the master runs FMI 2.0 FMUs only")
    tag, label = _INTERFACES[kind]
    element = root.find(tag)
    if element is None:
        provided = [lab for t, lab in _INTERFACES.values() if root.find(t) is not None]
        raise UnsupportedFmuError(f"{where}: no {label} interface (kind = '{kind}'); the FMU provides "
                                  f"{', '.join(provided) or 'neither interface'}")
    model_id = element.get("modelIdentifier", "")
    binary = f"binaries/{PLATFORM}/{model_id}.so"
    if binary not in names:
        found = sorted({n.split("/")[1] for n in names if n.startswith("binaries/") and n.count("/") >= 2})
        raise UnsupportedFmuError(f"{where}: no {PLATFORM} binary ({binary} is missing; binaries for: "
                                  f"{', '.join(found) or 'none'})")
    return model_id

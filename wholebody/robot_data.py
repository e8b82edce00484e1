"""Find the files of the optional ``example-robot-data`` package on disk, at run time.

``example-robot-data`` (``pip install 'visiwalk[robots]'``) ships URDF, SRDF and
meshes only, no Python module, under ``<prefix>/share/example-robot-data/robots/``.
The prefix depends on the installer: the environment's own prefix, the base
interpreter's, or the ``cmeel.prefix`` folder inside a site-packages directory
(the PyPI wheels). Nothing from it is vendored in visiwalk.
"""

from __future__ import annotations

import os
import site
import sys
from pathlib import Path

from visiwalk.errors import WholeBodyError

#: Environment variable naming the ``robots`` folder explicitly (checked first).
ENVIRONMENT_VARIABLE = "VISIWALK_ROBOT_DATA"

INSTALL_HINT = "install it with: pip install 'visiwalk[robots]'"


def _candidate_prefixes() -> list[Path]:
    prefixes = [Path(sys.prefix), Path(sys.base_prefix)]
    site_dirs = list(site.getsitepackages()) if hasattr(site, "getsitepackages") else []
    user_site = site.getusersitepackages() if hasattr(site, "getusersitepackages") else None
    if user_site:
        site_dirs.append(user_site)
    site_dirs += [entry for entry in sys.path if entry.endswith("site-packages")]
    prefixes += [Path(entry) / "cmeel.prefix" for entry in site_dirs]
    unique = []
    for prefix in prefixes:
        if prefix not in unique:
            unique.append(prefix)
    return unique


def robots_folder() -> Path | None:
    """The ``share/example-robot-data/robots`` folder, or None when not installed."""
    explicit = os.environ.get(ENVIRONMENT_VARIABLE)
    if explicit:
        return Path(explicit) if Path(explicit).is_dir() else None
    for prefix in _candidate_prefixes():
        folder = prefix / "share" / "example-robot-data" / "robots"
        if folder.is_dir():
            return folder
    return None


def robot_file(relative: str) -> Path:
    """A file of example-robot-data, e.g. ``"talos_data/robots/talos_reduced.urdf"``.

    Raises:
        WholeBodyError: The package is not installed or lacks the file.

    """
    folder = robots_folder()
    if folder is None:
        raise WholeBodyError(f"example-robot-data is not installed ({INSTALL_HINT})")
    path = folder / relative
    if not path.is_file():
        raise WholeBodyError(f"example-robot-data at {folder} has no {relative}")
    return path

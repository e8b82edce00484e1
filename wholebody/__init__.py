"""Whole-body feasibility of visiwalk walks on a humanoid model (pinocchio).

Entry points (``docs/wholebody.md``)::

    from visiwalk.wholebody import check_walk, load_profile
    report = check_walk("walk.json", "talos")
    report.feasible, report.first_infeasible

Submodules are imported lazily: ``import visiwalk.wholebody`` does not load pinocchio.
"""

from __future__ import annotations

import importlib

_EXPORTS = {
    "RobotProfile": "visiwalk.wholebody.profiles",
    "load_profile": "visiwalk.wholebody.profiles",
    "resolve_robot": "visiwalk.wholebody.profiles",
    "biped_profile": "visiwalk.wholebody.profiles",
    "BUILTIN_PROFILES": "visiwalk.wholebody.profiles",
    "RobotModel": "visiwalk.wholebody.model",
    "CheckSettings": "visiwalk.wholebody.check",
    "check_walk": "visiwalk.wholebody.check",
    "WholeBodyReport": "visiwalk.wholebody.report",
    "report_schema": "visiwalk.wholebody.report",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    if name in _EXPORTS:
        return getattr(importlib.import_module(_EXPORTS[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))

"""The whole-body report: value types, JSON form and its schema.

``WholeBodyReport.to_json()`` follows ``wholebody/schemas/wholebody-report.schema.json``
(angles in rad, lengths in m, times in s); per-sample rows only when the check
was asked for them (``CheckSettings.rows``). :meth:`WholeBodyReport.summary`
is the short form other documents embed (the walk JSON's ``wholebody`` key).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from importlib import resources

import numpy as np

#: Version of the report layout; bump on incompatible changes.
SCHEMA_VERSION = 1


@dataclass(frozen=True)
class Infeasibility:
    """The first infeasible sample.

    Attributes:
        t: Time, s.
        reason: ``"joint limit"`` or ``"unreachable"``.
        what: The joint beyond its limit, or the task with the largest residual.
        excess: Radians beyond the limit, or the residual (m or rad).

    """

    t: float
    reason: str
    what: str
    excess: float

    def describe(self) -> str:
        """One line, e.g. ``t = 3.2 s: leg_left_1_joint beyond its limit by 0.183 rad``."""
        if self.reason == "joint limit":
            return f"t = {self.t:g} s: {self.what} beyond its limit by {self.excess:.3g} rad"
        return f"t = {self.t:g} s: out of reach ({self.what} residual {self.excess:.3g})"


@dataclass(frozen=True)
class CameraSummary:
    """The camera's view of the landmark over the walk (angles in rad).

    Attributes:
        in_view_fraction: Fraction of samples with the landmark inside both FOV limits.
        max_off_axis: Largest angle between the optical axis and the line of sight.
        max_horizontal: Largest |horizontal angle|.
        max_vertical: Largest |vertical angle|.
        horizontal_half_angle: Horizontal half-FOV used.
        vertical_half_angle: Vertical half-FOV used.
        landmark_heights: Landmark heights used, m.
        eye_level: The heights are the default (camera height in the reference posture).

    """

    in_view_fraction: float
    max_off_axis: float
    max_horizontal: float
    max_vertical: float
    horizontal_half_angle: float
    vertical_half_angle: float
    landmark_heights: tuple[float, ...]
    eye_level: bool


@dataclass(frozen=True)
class WholeBodyReport:
    """Result of :func:`visiwalk.wholebody.check.check_walk`.

    ``peak_velocity`` (rad/s, finite differences between consecutive reachable
    samples) is informative: it does not enter ``feasible`` (the swing
    interpolation, not the walk, sets the joint rates between samples).
    Scalars are what the JSON holds; the arrays (``t``, ``margins``, ...) are
    per sample, for figures and for the optional rows: ``camera_track`` rows
    ``[x, y, heading]`` (camera position and the yaw of its optical axis, world),
    ``landmarks`` rows ``[x, y, z]`` (the active landmark), both empty without a map.
    """

    robot: str
    model_source: str
    urdf: str
    dof: int
    joints: tuple[str, ...]
    walk: str
    settings: dict
    samples: int
    feasible: bool
    infeasible_samples: int
    unreachable_samples: int
    limit_samples: int
    first_infeasible: Infeasibility | None
    worst_excess: dict
    smallest_margin: dict | None
    max_residual: dict
    camera: CameraSummary | None
    timings: dict
    walking_values: dict
    com_height: float
    lower: tuple[float, ...]
    upper: tuple[float, ...]
    peak_velocity: dict
    velocity_limit: dict
    t: np.ndarray = field(repr=False, compare=False)
    status: tuple[str, ...] = field(repr=False, compare=False)
    margins: np.ndarray = field(repr=False, compare=False)
    residuals: np.ndarray = field(repr=False, compare=False)
    iterations: np.ndarray = field(repr=False, compare=False)
    views: tuple = field(repr=False, compare=False)
    swing: tuple[str, ...] = field(repr=False, compare=False)
    camera_track: np.ndarray = field(repr=False, compare=False)
    landmarks: np.ndarray = field(repr=False, compare=False)
    include_rows: bool = False

    def binding_joints(self, count: int = 4) -> list[int]:
        """Indices of the ``count`` joints with the smallest margins over the walk."""
        reachable = np.array([status != "unreachable" for status in self.status])
        if not reachable.any():
            return []
        smallest = self.margins[reachable].min(axis=0)
        return [int(j) for j in np.argsort(smallest)[:count]]

    def summary(self) -> dict:
        """The short form: feasible, counts, first infeasible, smallest margin, camera fraction."""
        return _clean({
            "robot": self.robot, "model_source": self.model_source, "feasible": self.feasible,
            "samples": self.samples, "infeasible_samples": self.infeasible_samples,
            "first_infeasible": _infeasibility(self.first_infeasible),
            "smallest_margin": self.smallest_margin,
            "camera_in_view_fraction": None if self.camera is None else self.camera.in_view_fraction,
            "max_off_axis": None if self.camera is None else self.camera.max_off_axis,
        })

    def to_json(self) -> dict:
        """The JSON document (``wholebody-report.schema.json``)."""
        from visiwalk.wholebody.ik import TASKS

        document = {
            "schema_version": SCHEMA_VERSION,
            "units": {"length": "m", "angle": "rad", "time": "s"},
            "robot": {"name": self.robot, "model_source": self.model_source, "urdf": self.urdf,
                      "dof": self.dof, "joints": list(self.joints),
                      "limits": {name: [lo, hi] for name, lo, hi in zip(self.joints, self.lower, self.upper,
                                                                          strict=True)},
                      "walking": dict(self.walking_values)},
            "walk": self.walk,
            "settings": dict(self.settings),
            "com_height": self.com_height,
            "samples": self.samples,
            "feasible": self.feasible,
            "infeasible_samples": self.infeasible_samples,
            "unreachable_samples": self.unreachable_samples,
            "limit_samples": self.limit_samples,
            "first_infeasible": _infeasibility(self.first_infeasible),
            "worst_excess": dict(self.worst_excess),
            "smallest_margin": self.smallest_margin,
            "joint_margins": self._joint_margins(),
            "peak_joint_velocity": dict(self.peak_velocity),
            "velocity_limits_exceeded": sorted(name for name, value in self.peak_velocity.items()
                                               if value > self.velocity_limit[name]),
            "max_residual": dict(self.max_residual),
            "camera": None if self.camera is None else {
                "in_view_fraction": self.camera.in_view_fraction,
                "max_off_axis": self.camera.max_off_axis,
                "max_horizontal": self.camera.max_horizontal,
                "max_vertical": self.camera.max_vertical,
                "horizontal_half_angle": self.camera.horizontal_half_angle,
                "vertical_half_angle": self.camera.vertical_half_angle,
                "landmark_heights": list(self.camera.landmark_heights),
                "eye_level": self.camera.eye_level,
            },
            "timings": dict(self.timings),
        }
        if self.include_rows:
            rows = []
            for k in range(self.samples):
                row = {"t": float(self.t[k]), "status": self.status[k], "swing": self.swing[k],
                       "iterations": int(self.iterations[k]),
                       "residuals": {task: float(self.residuals[k, i]) for i, task in enumerate(TASKS)},
                       "margins": {name: float(self.margins[k, j]) for j, name in enumerate(self.joints)}}
                if self.views:
                    view = self.views[k]
                    row["camera"] = {"horizontal": view.horizontal, "vertical": view.vertical,
                                     "off_axis": view.off_axis, "in_view": view.in_view}
                rows.append(row)
            document["rows"] = rows
        return _clean(document)

    def _joint_margins(self) -> dict:
        reachable = np.array([status != "unreachable" for status in self.status])
        if not reachable.any():
            return {}
        smallest = self.margins[reachable].min(axis=0)
        return {name: float(value) for name, value in zip(self.joints, smallest, strict=True)}


def _infeasibility(item: Infeasibility | None) -> dict | None:
    if item is None:
        return None
    return {"t": item.t, "reason": item.reason, "what": item.what, "excess": item.excess}


def _clean(value):
    """Plain JSON types; NaN and infinities become None."""
    if isinstance(value, dict):
        return {str(key): _clean(item) for key, item in value.items()}
    if isinstance(value, list | tuple):
        return [_clean(item) for item in value]
    if isinstance(value, bool | np.bool_):
        return bool(value)
    if isinstance(value, int | np.integer):
        return int(value)
    if isinstance(value, float | np.floating):
        return float(value) if math.isfinite(value) else None
    return value


def report_schema() -> dict:
    """The JSON Schema of :meth:`WholeBodyReport.to_json` documents."""
    text = resources.files("visiwalk.wholebody").joinpath("schemas/wholebody-report.schema.json").read_text()
    return json.loads(text)

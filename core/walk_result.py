"""What :func:`visiwalk.walk` returns: :class:`Walk` (plan, fields, closed-loop result, metrics, outcome).

A :class:`Walk` holds every stage's value of one walk
(:mod:`visiwalk.pipeline`): the map and settings, the global plan, the
heading fields, the generator's :class:`visiwalk.pg.result.WalkResult`, the
metrics, the replannings and the verification with the outcome; it writes its
JSON document and figures on request. :mod:`visiwalk.pipeline` re-exports it.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field

import numpy as np

from visiwalk.maps.model import Map
from visiwalk.maps.types import Pose2D
from visiwalk.pg.result import WalkResult
from visiwalk.planner.field import HeadingField
from visiwalk.planner.plan_result import GlobalPlan
from visiwalk.verification import Verification
from visiwalk.walk_settings import WalkSettings


@dataclass(frozen=True, eq=False)
class Walk:
    """Everything a walk produced: what :func:`visiwalk.pipeline.walk` returns.

    Attributes:
        map: The map walked on.
        settings: The walk options.
        plan: The global plan.
        fields: One heading field per sub-segment.
        result: The closed-loop walk (footsteps, CoM, CoP, trunk yaw, timings).
        metrics: Walk metrics (:mod:`visiwalk.metrics`).
        active_segment: ``(n,)`` sub-segment active at each CoM sample.
        stage_times: Wall time of each stage, s (``plan``, ``fields``, ``walk``,
            ``wholebody`` when checked).
        wholebody: The whole-body report (:class:`visiwalk.wholebody.WholeBodyReport`)
            when ``settings.wholebody``, else None.
        replans: The replannings of the walk (:class:`visiwalk.recovery.Replan`), in order;
            ``fields`` holds the first plan's fields, then each new plan's.
        verification: The independent check of the walk
            (:class:`visiwalk.verification.Verification`): ``outcome`` and its reasons.
    """

    map: Map = field(repr=False)
    settings: WalkSettings
    plan: GlobalPlan = field(repr=False)
    fields: tuple[HeadingField, ...] = field(repr=False)
    result: WalkResult = field(repr=False)
    metrics: dict
    active_segment: np.ndarray = field(repr=False)
    stage_times: dict
    wholebody: object = field(default=None, repr=False)
    verification: Verification | None = None
    replans: tuple = ()

    @property
    def outcome(self) -> str:
        """``reached``, ``collided``, ``missed``, ``lost_view`` or ``infeasible``.

        Decided by :func:`visiwalk.verification.verify` from the walk's arrays.
        """
        return "reached" if self.verification is None else self.verification.outcome

    @property
    def outcome_reasons(self) -> tuple[str, ...]:
        """Why the walk is not ``reached`` (one sentence per failed check)."""
        return () if self.verification is None else self.verification.reasons

    def subsegments(self) -> tuple:
        """The sub-segments walked, in the order of :attr:`fields`: the first plan's, then each replan's."""
        return tuple(self.plan.subsegments) + tuple(
            segment for replanned in self.replans if replanned.plan is not None
            for segment in replanned.plan.subsegments)

    @property
    def start(self) -> Pose2D:
        """Start pose of the walk."""
        return self.plan.start

    @property
    def goal(self) -> Pose2D:
        """Goal pose of the walk."""
        return self.plan.goal

    def to_json(self) -> dict:
        """The JSON document ``visiwalk walk`` writes (:func:`visiwalk.results.walk_document`)."""
        from visiwalk.results import walk_document

        return walk_document(self)

    def save(self, path: str | os.PathLike) -> None:
        """Write :meth:`to_json` to a ``.json`` file atomically (:mod:`visiwalk.output`).

        Raises:
            InputError: The folder is missing or the file cannot be written.
        """
        from visiwalk.output import json_bytes, write_file

        write_file(path, json_bytes(self.to_json()))

    def plot(self, path: str | os.PathLike, *, velocities: bool = False, title: str | None = None) -> None:
        """Write a figure of the walk (``.png``, ``.svg`` or ``.pdf``, after the suffix).

        Args:
            path: The figure file.
            velocities: The velocity profiles (``visiwalk walk --plot-velocities``)
                instead of the top view (``--plot``).
            title: Figure title (default: the map and the walk options).

        Raises:
            InputError: Another suffix, or the file cannot be written.
        """
        from visiwalk.cli.walk_plot import velocity_figure, walk_figure
        from visiwalk.output import figure_bytes, write_file

        title = self.title() if title is None else title
        if velocities:
            figure = velocity_figure(self, title=title)
        else:
            figure = walk_figure(self.map, self, title=title, lateral=self.settings.lateral)
        write_file(path, figure_bytes(figure, path))

    def title(self) -> str:
        """Short description for figures: the map, the field kind and the noise."""
        settings = self.settings
        text = f"{self.map.name}: {'lateral' if settings.lateral else 'non-holonomic'} field"
        if settings.noisy:
            text += f", noise {settings.noise_label()}"
        return text

    def summary(self) -> str:
        """One line: outcome, steps, time, path, final position and yaw error, clearance, time in view."""
        metrics = self.metrics
        clearance = metrics["min_clearance_m"]
        verification = self.verification
        com_clearance = None if verification is None else verification.com_clearance_m
        clearance_text = ("no obstacles" if clearance is None else
                          f"clearance soles {clearance:.3f} m"
                          + ("" if com_clearance is None else
                             f", CoM {com_clearance - verification.robot_radius_m:+.3f} m beyond the radius"))
        return (
            f"{self.outcome}: {metrics['steps']} steps, {metrics['walking_time_s']:.1f} s, CoM path "
            f"{metrics['path_length_m']:.2f} m (plan {self.plan.length:.2f} m, "
            f"{len(self.plan.subsegments)} sub-segments), final error "
            f"{metrics['final_position_error_m']:.3f} m / {metrics['final_yaw_error_rad']:.3f} rad, "
            f"{clearance_text}, landmark in FOV "
            f"{100 * metrics['landmark_in_fov_fraction']:.1f} % of {metrics['walking_time_s']:.1f} s"
            + ("" if verification is None else
               f" ({100 * verification.landmark_in_fov_promised_fraction:.1f} % where the plan keeps it in "
               f"view, {100 * verification.view_promised_fraction:.0f} % of the walk)")
            + f", in-place rotations {metrics['in_place_rotations']}, peak foot yaw rate "
            f"{math.degrees(metrics['peak_foot_yaw_rate_rad_s']):.1f} °/s"
        )

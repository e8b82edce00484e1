"""Hand-written mutation testing: plausible one-line bugs, each against its module's own tests.

Each mutant replaces one exact piece of source text (found by text, never by
line number, so it survives code moving around; a file may be given as
several candidate paths, e.g. before and after a module moved) by a plausible
bug, runs that module's own test files with ``pytest -x`` under a timeout, and
restores the file. A mutant is *killed* when the tests fail within the
timeout (hypothesis without shrinking: the ``mutation`` profile of
``tests/conftest.py``); *survived* when they pass; *timeout* counts as not killed (the
target is a kill by the module's own tests in <= 30 s); *stale* means the
text is no longer in the file (the mutant needs updating) and is reported
apart, not counted.

The set below was chosen independently of issue #15's list: off-by-a-factor
formulas, dropped negations, swapped signs, wrong comparison operators,
confused half/full widths, across maps, planner, pg and the metrics.

    python tools/mutation.py                 # every mutant, 30 s each
    python tools/mutation.py --only maps-    # names starting with maps-
    python tools/mutation.py --list          # the mutants and whether their text is found

The source files are modified in place (the package is installed editable)
and always restored, also on Ctrl-C; do not run it while editing those files.
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


@dataclass(frozen=True)
class Mutant:
    """One plausible bug.

    Attributes:
        name: Short unique name, prefixed by the package.
        files: Candidate source paths (relative to the repo); the first one
            holding ``before`` is mutated.
        before: Exact text replaced (must occur once).
        after: The bug.
        tests: The module's own test files (those that exist are run).
        why: What the bug would do.
        batch: 1 for the first set (the tests were completed against its
            survivors), 2 for a held-out set written afterwards (run blind
            once: 5/12, then its holes were closed), 3 and 4 for further
            held-out sets, each run blind once and reported as it came out
            (3: 7/12, then closed); 5 is a blind set chosen from the source
            alone for issue #15's target, run once and left as measured.
    """

    name: str
    files: tuple[str, ...]
    before: str
    after: str
    tests: tuple[str, ...]
    why: str
    batch: int = 1


MAPS_TESTS = ("tests/test_maps_geometry.py",)
METRICS_FILES = ("core/metrics.py", "cli/metrics.py")
METRICS_TESTS = ("tests/test_metrics.py",)

MUTANTS: tuple[Mutant, ...] = (
    # ------------------------------------------------------------------ maps
    Mutant("maps-outward-radius", ("maps/geometry.py",),
           "return radius / math.cos(math.pi / (4 * quad_segments))",
           "return radius * math.cos(math.pi / (4 * quad_segments))",
           MAPS_TESTS, "polygonised disks cut inside the true circle: inflation not conservative"),
    Mutant("maps-keep-out-min", ("maps/model.py",),
           "keep_out_radius = max(landmark.range_min, self.robot.radius)",
           "keep_out_radius = min(landmark.range_min, self.robot.radius)",
           MAPS_TESTS, "the robot may stand closer to the landmark than range_min"),
    Mutant("maps-free-any-and", ("maps/model.py",),
           "result |= shapely.contains_xy(item.free_space, points[..., 0], points[..., 1])",
           "result &= shapely.contains_xy(item.free_space, points[..., 0], points[..., 1])",
           MAPS_TESTS, "is_free_any answers 'free for every landmark' (never true from all False)"),
    Mutant("maps-sees-negation", ("maps/model.py",),
           "visible[candidates] = ~shapely.intersects(self.obstacle_geometry, lines)",
           "visible[candidates] = shapely.intersects(self.obstacle_geometry, lines)",
           MAPS_TESTS, "line of sight inverted"),
    Mutant("maps-feet-bounds-intersects", ("maps/model.py",),
           "outside = ~shapely.within(feet, self.bounds_polygon)",
           "outside = ~shapely.intersects(feet, self.bounds_polygon)",
           MAPS_TESTS, "a sole straddling the map border counts as inside"),
    Mutant("maps-rectangle-rotation", ("maps/io.py",),
           "rotation = np.array([[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]])",
           "rotation = np.array([[math.cos(yaw), math.sin(yaw)], [-math.sin(yaw), math.cos(yaw)]])",
           MAPS_TESTS, "rectangle obstacles rotated the wrong way"),
    Mutant("maps-sole-half-width", ("maps/types.py",),
           "half_length, half_width = foot_length / 2.0, foot_width / 2.0",
           "half_length, half_width = foot_length / 2.0, foot_width",
           MAPS_TESTS, "soles twice as wide as the robot's"),
    Mutant("maps-obstacle-outside-bounds", ("maps/io.py",),
           "if not bounds_polygon.covers(polygon):",
           "if not bounds_polygon.intersects(polygon):",
           ("tests/test_maps_io.py",), "an obstacle partly outside the map is accepted"),
    # --------------------------------------------------------------- planner
    Mutant("planner-spiral-radius-sign", ("planner/primitives.py",),
           "rho = rho0 - self.direction * math.cos(self.alpha) * s",
           "rho = rho0 + self.direction * math.cos(self.alpha) * s",
           ("tests/test_primitives.py",), "forward spirals move away from the landmark"),
    Mutant("planner-line-direction", ("planner/primitives.py",),
           "rows[:, 0] = self.start.x + self.direction * s * cos_h",
           "rows[:, 0] = self.start.x + s * cos_h",
           ("tests/test_primitives.py",), "backward lines sampled forward along x"),
    Mutant("planner-bearing-tolerance", ("planner/path_check.py", "planner/global_planner.py"),
           "if np.any(np.abs(bearings) > self.phi + BEARING_TOLERANCE):",
           "if np.any(np.abs(bearings) > self.phi + 0.05):",
           ("tests/test_global_planner_validity.py",), "paths up to 3 degrees outside the FOV accepted"),
    Mutant("planner-switch-yaw-condition", ("planner/coviewability.py", "planner/global_planner.py"),
           "if following != landmark and not self.sees(following, probe):",
           "if following != landmark and self.sees(following, probe):",
           ("tests/test_global_planner_validity.py",), "sub-goal yaws at landmark switches chosen backwards"),
    Mutant("planner-footstep-turn-abs", ("planner/footprints.py",),
           "turned = np.concatenate([[0.0], np.cumsum(np.abs(np.diff(path[:, 2])))])",
           "turned = np.concatenate([[0.0], np.cumsum(np.diff(path[:, 2]))])",
           ("tests/test_footprints.py",), "right turns never limit a step's yaw change"),
    Mutant("planner-lateral-band-width", ("planner/field.py",),
           "lateral = near_regions & (locus_distance <= 0.5 * lateral_width) & (lateral_width > 0.0)",
           "lateral = near_regions & (locus_distance <= lateral_width) & (lateral_width > 0.0)",
           ("tests/test_field.py",), "lateral band twice as wide (full width taken as half width)"),
    # --------------------------------------------------------------------- pg
    Mutant("pg-lipm-jerk-coefficient", ("pg/lipm.py",),
           "control = np.array([period**3 / 6.0, period**2 / 2.0, period])",
           "control = np.array([period**3 / 2.0, period**2 / 2.0, period])",
           ("tests/test_pg_lipm.py",), "jerk integrated into the position with 1/2 instead of 1/6"),
    Mutant("pg-hip-bounds-right", ("pg/orientation.py",),
           "return -hip_max, -hip_min",
           "return hip_min, hip_max",
           ("tests/test_pg_orientation.py",), "the right leg's hip yaw limits not mirrored"),
    Mutant("pg-fov-margin-sign", ("pg/orientation.py",),
           "width = max(half_angle - margin, 0.0)",
           "width = max(half_angle + margin, 0.0)",
           ("tests/test_pg_orientation.py",), "the FOV window widened by the margin instead of shrunk"),
    Mutant("pg-ar1-innovation", ("pg/noise.py",),
           "value = a * memory + math.sqrt(1.0 - a * a) * fresh",
           "value = a * memory + (1.0 - a * a) * fresh",
           ("tests/test_pg_noise.py",), "AR(1) noise loses its stationary spread"),
    Mutant("pg-step-noise-redraw", ("pg/noise.py",),
           "if memory is None or landed:",
           "if memory is None or not landed:",
           ("tests/test_pg_noise.py",), "step noise redrawn between landings, held at them"),
    Mutant("pg-support-alternation", ("pg/support.py",),
           "return self.first_support if step % 2 == 0 else other_side(self.first_support)",
           "return self.first_support if step % 2 == 1 else other_side(self.first_support)",
           ("tests/test_pg_feet.py", "tests/test_pg_generator.py"), "support sides swapped"),
    # ---------------------------------------------------------------- metrics
    Mutant("metrics-rotation-radius", METRICS_FILES,
           "(speed < ROTATION_RADIUS_MAX * np.abs(yaw_rate))",
           "(speed < ROTATION_RADIUS_MAX / np.abs(yaw_rate))",
           METRICS_TESTS, "turning radius threshold divided instead of multiplied"),
    Mutant("metrics-final-position-last-step", METRICS_FILES,
           "last_two = footsteps[-2:]",
           "last_two = footsteps[-1:]",
           METRICS_TESTS, "final position from the last footstep instead of the feet midpoint"),
    Mutant("metrics-fov-abs", METRICS_FILES,
           "alpha = np.abs(bearing(com[:, 1:3], trunk_yaw[:, 1], landmark))",
           "alpha = bearing(com[:, 1:3], trunk_yaw[:, 1], landmark)",
           METRICS_TESTS, "a landmark on the right counts as in view at any bearing"),
    Mutant("metrics-swing-duration", METRICS_FILES,
           "duration = step.t_start - earlier.t_end",
           "duration = step.t_end - earlier.t_end",
           METRICS_TESTS, "swing time includes the next support phase"),
    # ------------------------------------------ batch 2: held out, run blind once
    Mutant("maps-buffer-simplify-sign", ("maps/geometry.py",),
           "distance = outward_radius(radius, quad_segments) * (1.0 + BUFFER_SIMPLIFY_FACTOR)",
           "distance = outward_radius(radius, quad_segments) * (1.0 - BUFFER_SIMPLIFY_FACTOR)",
           MAPS_TESTS, "GEOS's input simplification compensated the wrong way", 2),
    Mutant("maps-segment-free-intersects", ("maps/model.py",),
           "return bool(free.covers(LineString([start, end])))",
           "return bool(free.intersects(LineString([start, end])))",
           MAPS_TESTS, "a segment counts as free when any part of it is", 2),
    Mutant("maps-range-equal", ("maps/io.py",),
           "if not range_max > range_min:",
           "if not range_max >= range_min:",
           ("tests/test_maps_io.py",), "a landmark with an empty range ring accepted", 2),
    Mutant("maps-robot-zero", ("maps/io.py",),
           "elif not value > 0:",
           "elif not value >= 0:",
           ("tests/test_maps_io.py",), "a robot of zero size accepted", 2),
    Mutant("planner-rotation-sample-abs", ("planner/primitives.py",),
           "count = max(1, math.ceil(abs(self.angle) / angle_step - 1e-12))",
           "count = max(1, math.ceil(self.angle / angle_step - 1e-12))",
           ("tests/test_primitives.py",), "clockwise rotations sampled at their ends only", 2),
    Mutant("planner-split-fraction", ("planner/path_split.py", "planner/global_planner.py"),
           "fraction = (total / 2.0 - cumulative[leg]) / legs[leg]",
           "fraction = (total / 2.0 - cumulative[leg]) / total",
           ("tests/test_global_planner_validity.py", "tests/test_global_planner.py"),
           "the split point is not the arc-length middle of the roadmap path", 2),
    Mutant("pg-side-sign", ("pg/feet.py",),
           'return 1.0 if side == "left" else -1.0',
           'return -1.0 if side == "left" else 1.0',
           ("tests/test_pg_feet.py",), "left and right feet placed on the wrong sides", 2),
    Mutant("pg-lipm-velocity-lag", ("pg/lipm.py",),
           "Pvu = np.where(lower, (1.0 + 2.0 * lag) * period**2 / 2.0, 0.0)",
           "Pvu = np.where(lower, (1.0 + lag) * period**2 / 2.0, 0.0)",
           ("tests/test_pg_lipm.py",), "the velocity preview matrix loses half of the lag term", 2),
    Mutant("pg-landing-sample", ("pg/support.py",),
           "return 0 if step <= 0 else self.double_support_samples + self.step_samples * step",
           "return 0 if step <= 0 else self.double_support_samples + self.step_samples * (step - 1)",
           ("tests/test_pg_feet.py",), "every landing one step period early", 2),
    Mutant("metrics-steps-count", METRICS_FILES,
           '"steps": max(0, len(footsteps) - 2),',
           '"steps": max(0, len(footsteps) - 1),',
           METRICS_TESTS, "the initial stance counted as a step", 2),
    Mutant("metrics-first-liftoff", METRICS_FILES,
           "first_liftoff = min(step.t_end for step in footsteps[:2])",
           "first_liftoff = max(step.t_end for step in footsteps[:2])",
           METRICS_TESTS, "turns during the first step not counted en route", 2),
    Mutant("metrics-yaw-unwrap", METRICS_FILES,
           "yaw = np.unwrap(trunk_yaw[:, 1])",
           "yaw = trunk_yaw[:, 1]",
           METRICS_TESTS, "a trunk yaw crossing pi looks like a 2 pi turn", 2),
    # ------------------------------------------ batch 3: held out, reported as run
    Mutant("maps-wrap-angle-edge", ("maps/types.py",),
           "return wrapped if wrapped < math.pi else -math.pi",
           "return wrapped",
           ("tests/test_maps_types.py",), "wrap_angle may return +pi (outside [-pi, pi))", 3),
    Mutant("maps-wrap-angles-strict", ("maps/types.py",),
           "return wrapped - 2.0 * np.pi * (wrapped >= np.pi)",
           "return wrapped - 2.0 * np.pi * (wrapped > np.pi)",
           ("tests/test_maps_types.py",), "wrap_angles may return +pi", 3),
    Mutant("maps-unique-names", ("maps/io.py",),
           "        seen.add(name)",
           "        seen.discard(name)",
           ("tests/test_maps_io.py",), "duplicate landmark or query names accepted", 3),
    Mutant("maps-clip-on-the-line", ("maps/regions.py",),
           "        if value <= 0.0:\n            kept.append(current)",
           "        if value < 0.0:\n            kept.append(current)",
           ("tests/test_regions.py",), "a vertex exactly on the cutting line is dropped", 3),
    Mutant("planner-attach-nearest-only", ("planner/roadmap.py",),
           "for count in (min(nearest, roadmap.size), roadmap.size):",
           "for count in (min(nearest, roadmap.size),):",
           ("tests/test_roadmap.py",), "no fallback to every vertex when the nearest ones are hidden", 3),
    Mutant("planner-foot-offset", ("planner/footprints.py",),
           "foot_y = y + sign * half * math.cos(yaw)",
           "foot_y = y + sign * half * math.sin(yaw)",
           ("tests/test_footprints.py",), "footprints not beside the path when it turns", 3),
    Mutant("pg-lipm-cop-sign", ("pg/lipm.py",),
           "Pzu = Ppu - ratio * Pau",
           "Pzu = Ppu + ratio * Pau",
           ("tests/test_pg_lipm.py",), "the CoP preview adds the cart-table term", 3),
    Mutant("pg-constant-reference-rotation", ("pg/reference.py",),
           "velocity_x * cosine - velocity_y * sine",
           "velocity_x * cosine + velocity_y * sine",
           ("tests/test_pg_reference.py", "tests/test_pg_formulation.py", "tests/test_pg_generator.py"),
           "a lateral reference rotated into the world frame with the wrong sign", 3),
    Mutant("pg-field-reference-sign", ("pg/reference.py",),
           "a_y, b_y = -speed * cosine * gradient_x, -speed * cosine * gradient_y",
           "a_y, b_y = speed * cosine * gradient_x, speed * cosine * gradient_y",
           ("tests/test_pg_reference.py", "tests/test_pg_formulation.py", "tests/test_pg_generator.py"),
           "the y velocity's linearisation in the field has the wrong sign", 3),
    Mutant("core-sample-std", ("core/statistics.py",),
           '"std": _stats.stdev(defined) if len(defined) > 1 else 0.0,',
           '"std": _stats.pstdev(defined) if len(defined) > 1 else 0.0,',
           ("tests/test_statistics.py",), "population instead of sample standard deviation", 3),
    Mutant("core-saturated-share", ("core/statistics.py",),
           "return bool(np.mean(at_cap) > share)",
           "return bool(np.mean(at_cap) >= share)",
           ("tests/test_statistics.py",), "exactly half the runs at the cap count as saturated", 3),
    Mutant("metrics-final-landing", METRICS_FILES,
           "final_landing = max(step.t_start for step in footsteps[-2:])",
           "final_landing = min(step.t_start for step in footsteps[-2:])",
           METRICS_TESTS, "turns during the last step not counted en route", 3),
    # ------------------------------------------ batch 4: held out, reported as run
    Mutant("planner-field-nearest-floor", ("planner/field.py",),
           "ix = np.clip(np.rint((np.asarray(x, dtype=float) - self.x[0]) / self.resolution),",
           "ix = np.clip(np.floor((np.asarray(x, dtype=float) - self.x[0]) / self.resolution),",
           ("tests/test_field.py",), "the node left of a point instead of the nearest", 4),
    Mutant("planner-field-grid-count", ("planner/field.py",),
           "count_x = math.floor((xmax - xmin) / resolution + 1e-9) + 1",
           "count_x = math.floor((xmax - xmin) / resolution + 1e-9)",
           ("tests/test_field.py",), "the grid misses its last column", 4),
    Mutant("planner-heading-offset-sign", ("planner/plan_path.py", "planner/global_planner.py"),
           "return 2.0 * math.pi * round((reference - heading) / (2.0 * math.pi))",
           "return 2.0 * math.pi * round((heading - reference) / (2.0 * math.pi))",
           ("tests/test_global_planner_validity.py", "tests/test_global_planner.py"),
           "headings unwrapped away from the reference", 4),
    Mutant("pg-yaw-rate-bound", ("pg/formulation.py",),
           'ConstraintBlock("yaw_rate", rate, ca.DM.zeros(n) - rate_max, ca.DM.zeros(n) + rate_max),',
           'ConstraintBlock("yaw_rate", rate, ca.DM.zeros(n) - 2.0 * rate_max, ca.DM.zeros(n) + rate_max),',
           ("tests/test_pg_formulation.py", "tests/test_pg_turns.py"),
           "clockwise trunk turns allowed twice the rate", 4),
    Mutant("pg-feet-yaw-second-slot", ("pg/formulation.py",),
           'ca.vertcat(foot[0] - block["previous_yaw"], foot[1] - foot[0])',
           'ca.vertcat(foot[0] - block["previous_yaw"], foot[1] - block["previous_yaw"])',
           ("tests/test_pg_formulation.py", "tests/test_pg_turns.py"),
           "the second previewed foot's yaw limited against the wrong foot", 4),
    Mutant("pg-noise-yaw-sigma", ("pg/noise.py",),
           "rng.normal(0.0, sigma_xy), rng.normal(0.0, sigma_yaw)])",
           "rng.normal(0.0, sigma_xy), rng.normal(0.0, sigma_xy)])",
           ("tests/test_pg_noise.py",), "yaw noise drawn with the position's sigma", 4),
    Mutant("pg-generator-time", ("pg/generator.py",),
           "return round(self.iteration * self.parameters.sampling_period, 9)",
           "return round((self.iteration + 1) * self.parameters.sampling_period, 9)",
           ("tests/test_pg_generator.py",), "the generator's clock one period ahead", 4),
    Mutant("maps-farthest-corner", ("maps/geometry.py",),
           "return float(np.max(np.hypot(*(corners - np.asarray(point)).T)))",
           "return float(np.min(np.hypot(*(corners - np.asarray(point)).T)))",
           MAPS_TESTS, "shadows only exact up to the nearest map corner", 4),
    Mutant("maps-clearance-inflated", ("maps/model.py",),
           "                self.obstacle_geometry, shapely.points(points.reshape(-1, 2))",
           "                self.inflated_obstacles, shapely.points(points.reshape(-1, 2))",
           ("tests/test_maps_model.py", "tests/test_maps_geometry.py"),
           "clearance measured to the inflated obstacles", 4),
    Mutant("maps-fov-half-turn", ("maps/io.py",),
           "if not 0.0 < value < math.pi:",
           "if not 0.0 < value <= math.pi:",
           ("tests/test_maps_io.py",), "a 180 degree half-angle (a full circle) accepted", 4),
    Mutant("metrics-path-length-x", METRICS_FILES,
           '"path_length_m": float(np.sum(np.hypot(*np.diff(com[:, 1:], axis=0).T))),',
           '"path_length_m": float(np.sum(np.abs(np.diff(com[:, 1], axis=0)))),',
           METRICS_TESTS, "path length along x only", 4),
    Mutant("metrics-swing-pairs", METRICS_FILES,
           "        previous[step.side] = step",
           "        previous[step.side] = previous.get(step.side, step)",
           METRICS_TESTS, "every swing compared with the first placement of that foot", 4),
    # ------------------------------------------------- batch 5 (blind, issue #15 target)
    # Chosen from the source alone (tests and earlier batches not read), run once blind.
    Mutant("b5-geometry-nearest-corner", ("maps/geometry.py",),
           "return float(np.max(np.hypot(*(corners - np.asarray(point)).T)))",
           "return float(np.min(np.hypot(*(corners - np.asarray(point)).T)))",
           MAPS_TESTS, "shadow reach = nearest map corner: far shadows truncated, hidden points visible", 5),
    Mutant("b5-model-sees-range-or", ("maps/model.py",),
           "in_range = (distance >= item.range_min) & (distance <= item.range_max)",
           "in_range = (distance >= item.range_min) | (distance <= item.range_max)",
           ("tests/test_maps_model.py", "tests/test_maps_geometry.py"),
           "sees() ignores the landmark's range limits", 5),
    Mutant("b5-regions-clip-fraction", ("maps/regions.py",),
           "fraction = value / (value - next_value)",
           "fraction = next_value / (next_value - value)",
           ("tests/test_regions.py",), "clipped edge cut at 1 - t: wrong region polygon vertices", 5),
    Mutant("b5-io-rect-rotation", ("maps/io.py",),
           "return Polygon(corners @ rotation.T + [center_x, center_y])",
           "return Polygon(corners @ rotation + [center_x, center_y])",
           ("tests/test_maps_io.py",), "rectangle obstacles rotated by -yaw", 5),
    Mutant("b5-canonical-tau-factor", ("planner/canonical.py",),
           "tau = -2.0 * tan * math.log(sin)",
           "tau = -tan * math.log(sin)",
           ("tests/test_synthesis.py",), "spiral angle tau halved: wrong psi_max and arm angles", 5),
    Mutant("b5-synthesis-cusp-sign", ("planner/synthesis.py",),
           "cusp = np.sqrt(a * b) * np.exp(-0.5 * delta * k.cot)",
           "cusp = np.sqrt(a * b) * np.exp(0.5 * delta * k.cot)",
           ("tests/test_synthesis.py",), "vectorised T*T cusp radius grows with delta", 5),
    Mutant("b5-optimal-backward-heading", ("planner/optimal_path.py",),
           "return -1, math.atan2(-dy, -dx)",
           "return -1, math.atan2(dy, dx)",
           ("tests/test_synthesis.py",), "direct backward line starts facing the goal instead of away", 5),
    Mutant("b5-footprints-lateral-sign", ("planner/footprints.py",),
           "foot_x = x - sign * half * math.sin(yaw)",
           "foot_x = x + sign * half * math.sin(yaw)",
           ("tests/test_footprints.py",), "feet offset along the wrong x direction when yaw != 0", 5),
    Mutant("b5-field-count-x", ("planner/field.py",),
           "count_x = math.floor((xmax - xmin) / resolution + 1e-9) + 1",
           "count_x = math.floor((xmax - xmin) / resolution + 1e-9)",
           ("tests/test_field.py",), "heading-field grid misses its last column (x = xmax)", 5),
    Mutant("b5-roadmap-switch-target", ("planner/roadmap.py",),
           "b_nodes = switches[:, 2] * vertex_count + switches[:, 0]",
           "b_nodes = switches[:, 1] * vertex_count + switches[:, 0]",
           ("tests/test_roadmap.py",), "landmark switch edges lead back to the same landmark layer", 5),
    Mutant("b5-global-coviewable-half", ("planner/coviewability.py", "planner/global_planner.py"),
           "return abs(gap) <= 2.0 * self.phi * (1.0 - HEADING_MARGIN)",
           "return abs(gap) <= self.phi * (1.0 - HEADING_MARGIN)",
           ("tests/test_global_planner_validity.py", "tests/test_global_planner.py"),
           "two landmarks co-viewable only within one half-FOV, not the full FOV", 5),
    Mutant("b5-lipm-pvu-lag", ("pg/lipm.py",),
           "Pvu = np.where(lower, (1.0 + 2.0 * lag) * period**2 / 2.0, 0.0)",
           "Pvu = np.where(lower, (1.0 + lag) * period**2 / 2.0, 0.0)",
           ("tests/test_pg_lipm.py",), "velocity prediction of past jerks under-weighted", 5),
    Mutant("b5-feet-double-width", ("pg/feet.py",),
           "parameters.cop_half_width + abs(offset[1]) / 2.0)",
           "parameters.cop_half_width + abs(offset[1]))",
           ("tests/test_pg_feet.py",), "double-support CoP region twice as wide as the feet span", 5),
    Mutant("b5-support-phase-off-by-one", ("pg/support.py",),
           "step = (sample - start) // self.step_samples",
           "step = (sample - start + 1) // self.step_samples",
           ("tests/test_pg_feet.py",), "last sample of every step attributed to the next step", 5),
    Mutant("b5-orientation-right-swap", ("pg/orientation.py",),
           "return -hip_max, -hip_min",
           "return -hip_min, -hip_max",
           ("tests/test_pg_orientation.py",), "right hip-yaw bounds not swapped (lower > upper)", 5),
    Mutant("b5-reference-ay-sign", ("pg/reference.py",),
           "a_y, b_y = -speed * cosine * gradient_x, -speed * cosine * gradient_y",
           "a_y, b_y = speed * cosine * gradient_x, speed * cosine * gradient_y",
           ("tests/test_pg_reference.py", "tests/test_pg_formulation.py", "tests/test_pg_generator.py"),
           "linearised field velocity: y component's heading derivative has the wrong sign", 5),
    Mutant("b5-obstacles-shift-sign", ("pg/obstacles.py",),
           "foot_b = foot.offsets - foot.normals @ shift",
           "foot_b = foot.offsets + foot.normals @ shift",
           ("tests/test_obstacle_walks.py",), "foot regions moved the wrong way into the estimate frame", 5),
    Mutant("b5-generator-jerk-copy", ("pg/generator.py",),
           "(self.com_y, jerk_y), (self.trunk, yaw_jerk)",
           "(self.com_y, jerk_x), (self.trunk, yaw_jerk)",
           ("tests/test_pg_generator.py",), "CoM y integrated with the x jerk (copy-paste)", 5),
    Mutant("b5-noise-ou-scale", ("pg/noise.py",),
           "value = a * memory + math.sqrt(1.0 - a * a) * fresh",
           "value = a * memory + math.sqrt(1.0 - a) * fresh",
           ("tests/test_pg_noise.py",), "correlated noise: stationary variance no longer sigma^2", 5),
    Mutant("b5-metrics-steps", METRICS_FILES,
           '"steps": max(0, len(footsteps) - 2),',
           '"steps": max(0, len(footsteps) - 1),',
           METRICS_TESTS, "step count includes one of the two initial placements", 5),
    Mutant("b5-metrics-rotation-speed", METRICS_FILES,
           "(speed < ROTATION_RADIUS_MAX * np.abs(yaw_rate))",
           "(speed > ROTATION_RADIUS_MAX * np.abs(yaw_rate))",
           METRICS_TESTS, "rotation episodes found while walking, not on the spot", 5),
    Mutant("b5-claim-heading-lag", ("core/claim_metrics.py",),
           "error = np.abs(_wrap(reference[:count, 1] - trunk_yaw[1:count + 1, 1]))",
           "error = np.abs(_wrap(reference[:count, 1] - trunk_yaw[:count, 1]))",
           ("tests/test_claim_metrics.py",), "heading error vs the trunk one sample early", 5),
    Mutant("b5-verification-yaw-noise-arg", ("core/verification.py",),
           "accepted_position, accepted_yaw = position_tolerance(noise_xy), yaw_tolerance(noise_yaw)",
           "accepted_position, accepted_yaw = position_tolerance(noise_xy), yaw_tolerance(noise_xy)",
           ("tests/test_verification.py",), "yaw tolerance scaled by the position noise", 5),
)


def locate(mutant: Mutant) -> Path | None:
    """The first candidate file that holds the mutant's text exactly once."""
    for relative in mutant.files:
        path = ROOT / relative
        if path.is_file() and path.read_text().count(mutant.before) == 1:
            return path
    return None


def run_tests(tests: list[str], timeout: float) -> tuple[str, float]:
    """Run the test files with ``pytest -x``; ("killed" | "survived" | "timeout", seconds)."""
    command = [sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", "--no-header", *tests]
    started = time.perf_counter()
    environment = dict(os.environ, VISIWALK_HYPOTHESIS_PROFILE="mutation")
    process = subprocess.Popen(command, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                               start_new_session=True, env=environment)
    try:
        code = process.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(process.pid, signal.SIGKILL)
        process.wait()
        return "timeout", time.perf_counter() - started
    elapsed = time.perf_counter() - started
    return ("survived" if code == 0 else "killed"), elapsed


def main() -> int:
    """Run the chosen mutants; exit 0 when every one was killed."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", default="", help="run the mutants whose name starts with this")
    parser.add_argument("--timeout", type=float, default=30.0, help="seconds per mutant (default 30)")
    parser.add_argument("--batch", type=int, default=0, help="only this batch, 1 to 5 (default all)")
    parser.add_argument("--list", action="store_true", help="list the mutants and exit")
    args = parser.parse_args()
    chosen = [mutant for mutant in MUTANTS
              if mutant.name.startswith(args.only) and args.batch in (0, mutant.batch)]
    if args.list:
        for mutant in chosen:
            path = locate(mutant)
            print(f"{mutant.batch} {mutant.name:<36} {path.relative_to(ROOT) if path else 'STALE'}  "
                  f"{mutant.why}")
        return 0
    results = []
    for mutant in chosen:
        path = locate(mutant)
        tests = [test for test in mutant.tests if (ROOT / test).is_file()]
        if path is None or not tests:
            results.append((mutant, "stale", 0.0))
            print(f"{mutant.name:<36} stale (text or tests not found)", flush=True)
            continue
        original = path.read_text()
        try:
            path.write_text(original.replace(mutant.before, mutant.after))
            outcome, elapsed = run_tests(tests, args.timeout)
        finally:
            path.write_text(original)
        results.append((mutant, outcome, elapsed))
        print(f"{mutant.batch} {mutant.name:<36} {outcome:<8} {elapsed:5.1f} s  {' '.join(tests)}",
              flush=True)
    counted = [item for item in results if item[1] != "stale"]
    for batch in sorted({mutant.batch for mutant, _, _ in counted}):
        in_batch = [item for item in counted if item[0].batch == batch]
        batch_killed = sum(1 for item in in_batch if item[1] == "killed")
        print(f"batch {batch}: killed {batch_killed}/{len(in_batch)}")
    killed = sum(1 for item in counted if item[1] == "killed")
    slowest = max((elapsed for _, outcome, elapsed in counted if outcome == "killed"), default=0.0)
    print(f"killed {killed}/{len(counted)} = {100.0 * killed / max(len(counted), 1):.0f} % "
          f"(slowest kill {slowest:.1f} s, timeout {args.timeout:g} s); "
          f"stale {len(results) - len(counted)}")
    return 0 if killed == len(counted) else 1


if __name__ == "__main__":
    raise SystemExit(main())

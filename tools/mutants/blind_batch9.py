"""Batch 9: a blind, held-out set of plausible one-line bugs for issue #15 (written from the source alone).

Written by someone who read only the source (not tests/, not the other
batches), on source lines no earlier mutant touched, after the hardening
batches 10-15. Run once, blind (``python tools/mutation.py --batch 9``, load
about 1-2 on two cores): killed 37/40 (92.5 %), slowest kill 10.5 s.
Survivors, closed afterwards: ``b9-maps-io-grid-unknown-default-free``
(tests/test_maps_io.py) and ``b9-planner-path-check-spiral-margin-inverted``
(tests/test_path_check.py). ``b9-planner-optimal-path-line-only-if-longer``
behaved as equivalent: the same word, length, side and segment ends on 5000
random starts at phi = 20-80 deg.
"""
from mutant import Mutant

MUTANTS = [
    # ------------------------------------------------------------------ maps (9)
    Mutant(name="b9-maps-geometry-split-angle-mirrored", files=("maps/geometry.py",),
           before="angle = start_angle[edge] + fraction * sweep[edge]",
           after="angle = start_angle[edge] - fraction * sweep[edge]",
           tests=("tests/test_maps_geometry.py",),
           why="edges subtending more than 20 degrees are split at mirrored angles: the intermediate "
               "shadow quads are wrong and part of the shadow is lost (points hidden behind a wide, "
               "near obstacle count as visible)", batch=9),
    Mutant(name="b9-maps-types-from-limits-lower", files=("maps/types.py",),
           before="return cls(upper)",
           after="return cls(lower)",
           tests=("tests/test_maps_types.py",),
           why="FOV.from_limits(-phi, phi) builds a FOV of half-angle -phi, which raises ValueError", batch=9),  # noqa: E501
    Mutant(name="b9-maps-grid-pgm-16bit-at-255", files=("maps/grid.py",),
           before='dtype = np.dtype(">u2") if maxval > 255 else np.dtype("u1")',
           after='dtype = np.dtype(">u2") if maxval >= 255 else np.dtype("u1")',
           tests=("tests/test_maps_grid.py",),
           why="binary PGMs with maxval 255 (the usual map_saver output) are read as 16-bit words: "
               "truncated-file error or garbage shades", batch=9),
    Mutant(name="b9-maps-grid-rasterize-not-flipped", files=("maps/grid.py",),
           before="return shade[::-1], Pose2D(x0, y0, 0.0)",
           after="return shade, Pose2D(x0, y0, 0.0)",
           tests=("tests/test_maps_grid.py",),
           why="rasterize returns its image bottom row first although images are top row first: a "
               "written grid is upside down (obstacles mirrored about the middle row on reload)", batch=9),
    Mutant(name="b9-maps-grid-polygons-box-top-row", files=("maps/grid_polygons.py",),
           before="boxes = shapely.box(starts[first], rows[first], ends[first], last_row + 1)",
           after="boxes = shapely.box(starts[first], rows[first], ends[first], last_row)",
           tests=("tests/test_maps_grid_polygons.py",),
           why="cell_union drops the top row of every rectangle (one-row runs become degenerate): "
               "obstacle cells are no longer covered", batch=9),
    Mutant(name="b9-maps-regions-clearance-ignores-border", files=("maps/regions.py",),
           before="return min(border, float(self.inflated.distance(point)))",
           after="return float(self.inflated.distance(point))",
           tests=("tests/test_regions.py",),
           why="RegionBuilder.clearance of a free point near the eroded border ignores the border "
               "(too large whenever the border is nearer than the obstacles)", batch=9),
    Mutant(name="b9-maps-regions-box-xmin-min", files=("maps/regions.py",),
           before="box = (max(xmin, s[0] - self.reach), max(ymin, s[1] - self.reach),",
           after="box = (min(xmin, s[0] - self.reach), max(ymin, s[1] - self.reach),",
           tests=("tests/test_regions.py",),
           why="the region's box is not clipped to the eroded left border: a region grown near it "
               "reaches outside the map (closer than r to the border)", batch=9),
    Mutant(name="b9-maps-io-grid-unknown-default-free", files=("maps/io.py",),
           before='polygons = grid_obstacles(grid, unknown_is_obstacle=spec.get("unknown", "obstacle") == "obstacle",',  # noqa: E501
           after='polygons = grid_obstacles(grid, unknown_is_obstacle=spec.get("unknown", "free") == "obstacle",',  # noqa: E501
           tests=("tests/test_maps_io.py",),
           why="an occupancy_grid obstacle without an 'unknown' key treats unknown cells as free "
               "instead of the documented default 'obstacle'", batch=9),
    Mutant(name="b9-maps-model-feet-collide-and", files=("maps/model.py",),
           before='if backend == "shapely" or not self.obstacles:',
           after='if backend == "shapely" and not self.obstacles:',
           tests=("tests/test_maps_model.py", "tests/test_maps_collision.py"),
           why="feet_collide with the default shapely backend on a map with obstacles falls through to "
               "'unknown collision backend' (ValueError)", batch=9),
    # --------------------------------------------------------------- planner (13)
    Mutant(name="b9-planner-path-split-tangent-args-swapped", files=("planner/path_split.py",),
           before="tangent = math.atan2(direction[1], direction[0])",
           after="tangent = math.atan2(direction[0], direction[1])",
           tests=("tests/test_path_split.py",),
           why="the travel direction at a mid-leg split point is reflected about the diagonal "
               "(pi/2 - angle): wrong split heading", batch=9),
    Mutant(name="b9-planner-path-check-spiral-margin-inverted", files=("planner/path_check.py",),
           before="if len(spiral) > 1 and shapely.dwithin(",
           after="if len(spiral) > 1 and not shapely.dwithin(",
           tests=("tests/test_path_check.py",),
           why="paths with spirals are rejected when their spiral stays clear of the free-space "
               "boundary and accepted when it grazes it", batch=9),
    Mutant(name="b9-planner-footprints-side-sign-swapped", files=("planner/footprints.py",),
           before='sign = 1.0 if side == "left" else -1.0',
           after='sign = 1.0 if side == "right" else -1.0',
           tests=("tests/test_footprints.py",),
           why="left footprints are placed on the right of the path and right ones on the left", batch=9),
    Mutant(name="b9-planner-coviewability-switch-gap-no-abs", files=("planner/coviewability.py",),
           before="gap = np.abs(wrap_angles(directions[:, first] - directions[:, second]))",
           after="gap = wrap_angles(directions[:, first] - directions[:, second])",
           tests=("tests/test_coviewability.py", "tests/test_landmark_switch.py"),
           why="with the 'fov' policy a switch is allowed wherever the signed gap is negative, even "
               "when the two landmarks are more than 2 phi apart (blind switches)", batch=9),
    Mutant(name="b9-planner-coviewability-split-gap-reversed", files=("planner/coviewability.py",),
           before="gap = wrap_angle(directions[1] - directions[0])",
           after="gap = wrap_angle(directions[0] - directions[1])",
           tests=("tests/test_coviewability.py",),
           why="split_heading for two landmarks centres its window on the wrong side of the first "
               "landmark: the heading does not see the second one", batch=9),
    Mutant(name="b9-planner-plan-path-turn-at-goal", files=("planner/plan_path.py",),
           before="turn = _rotation_rows(segment.start.xy, heading, samples[0, 2])",
           after="turn = _rotation_rows(segment.goal.xy, heading, samples[0, 2])",
           tests=("tests/test_plan_path.py",),
           why="the in-place rotation before each sub-segment is placed at its goal: the sampled plan "
               "path starts at the goal instead of the start and jumps back", batch=9),
    Mutant(name="b9-planner-partition-p3-single-sin", files=("planner/partition.py",),
           before='"P3": (b / k.sin**2, -k.tau),',
           after='"P3": (b / k.sin, -k.tau),',
           tests=("tests/test_partition.py",),
           why="special point P3 is at rho_P / sin(phi) instead of rho_P / sin^2(phi)", batch=9),
    Mutant(name="b9-planner-partition-locus-frame-u-sign", files=("planner/partition.py",),
           before="u = dx * cos_p + dy * sin_p",
           after="u = dx * cos_p - dy * sin_p",
           tests=("tests/test_partition.py", "tests/test_field_locus.py"),
           why="locus_distance rotates points into a wrong canonical frame when the goal is not on the "
               "landmark's x axis: wrong distances to the rotation locus", batch=9),
    Mutant(name="b9-planner-roadmap-query-goal-links-free", files=("planner/roadmap_query.py",),
           before="goal_weights = np.maximum(goal_links.lengths, SWITCH_COST)",
           after="goal_weights = np.minimum(goal_links.lengths, SWITCH_COST)",
           tests=("tests/test_roadmap_query.py",),
           why="every goal link costs at most 1e-6 in Dijkstra: the last leg's length is ignored and "
               "the returned path is not the shortest", batch=9),
    Mutant(name="b9-planner-roadmap-query-always-directed", files=("planner/roadmap_query.py",),
           before="graph, directed=layered, indices=start_node, return_predecessors=True",
           after="graph, directed=True, indices=start_node, return_predecessors=True",
           tests=("tests/test_roadmap_query.py",),
           why="the one-layer graph (transitive switches, e.g. 'rotate') stores each roadmap edge once: "
               "searched as directed, edges can only be travelled from their first to their second "
               "vertex, so paths are longer or missing", batch=9),
    Mutant(name="b9-planner-optimal-path-line-only-if-longer", files=("planner/optimal_path.py",),
           before="if best is None or length <= best[0] * (1 + 1e-12):",
           after="if best is None or length >= best[0] * (1 + 1e-12):",
           tests=("tests/test_synthesis.py",),
           why="an admissible straight segment is kept only when it is not shorter than the canonical "
               "sub-arc: 'S' regions get longer curved words", batch=9),
    Mutant(name="b9-planner-global-planner-depth-min", files=("planner/global_planner.py",),
           before="self.max_depth = max(self.max_depth, depth)",
           after="self.max_depth = min(self.max_depth, depth)",
           tests=("tests/test_global_planner.py",),
           why="PlanStats.recursion_depth stays 0 even when the roadmap path was split", batch=9),
    Mutant(name="b9-planner-global-planner-goal-sees-first", files=("planner/global_planner.py",),
           before="goal_heading_sees_landmark=views.sees(last_landmark, goal),",
           after="goal_heading_sees_landmark=views.sees(first_landmark, goal),",
           tests=("tests/test_global_planner.py",),
           why="with several landmarks, goal_heading_sees_landmark tests the first sub-segment's "
               "landmark instead of the last one", batch=9),
    # -------------------------------------------------------------------- pg (11)
    Mutant(name="b9-pg-lipm-strict-lower-triangle", files=("pg/lipm.py",),
           before="lower = lag >= 0.0",
           after="lower = lag > 0.0",
           tests=("tests/test_pg_lipm.py",),
           why="the prediction matrices lose their diagonal: the jerk of a sample has no effect on the "
               "same sample's position, velocity, acceleration and CoP", batch=9),
    Mutant(name="b9-pg-lipm-ratio-inverted", files=("pg/lipm.py",),
           before="ratio = float(com_height) / float(gravity)",
           after="ratio = float(gravity) / float(com_height)",
           tests=("tests/test_pg_lipm.py",),
           why="the CoP prediction matrices Pzs/Pzu use g/h instead of h/g", batch=9),
    Mutant(name="b9-pg-feet-halfplanes-edges-backward", files=("pg/feet.py",),
           before="edges = np.roll(points, -1, axis=0) - points",
           after="edges = np.roll(points, 1, axis=0) - points",
           tests=("tests/test_pg_feet.py",),
           why="halfplanes builds inward normals: the half-planes describe the outside of the polygon "
               "(its interior points violate A q <= b)", batch=9),
    Mutant(name="b9-pg-support-horizon-off-by-one", files=("pg/support.py",),
           before="for begin, end, steps in timeline.segments(iteration + 1, horizon):",
           after="for begin, end, steps in timeline.segments(iteration, horizon):",
           tests=("tests/test_pg_support.py",),
           why="horizon_layout lays out samples k..k+N-1 instead of k+1..k+N: the support changes one "
               "sample early", batch=9),
    Mutant(name="b9-pg-orientation-blend-previous-weight", files=("pg/orientation.py",),
           before="coefficients[begin:end, 3 * index + 1] = weight_previous",
           after="coefficients[begin:end, 3 * index + 1] = weight_next",
           tests=("tests/test_pg_orientation.py",),
           why="the known part of the hip blend weighs d_p with the next-step weight: F-bar is not "
               "continuous at landings and differs from the select part", batch=9),
    Mutant(name="b9-pg-obstacles-shift-wrong-components", files=("pg/obstacles.py",),
           before="shift = np.asarray(offset, dtype=float)[:2]",
           after="shift = np.asarray(offset, dtype=float)[1:]",
           tests=("tests/test_pg_obstacles.py",),
           why="the region rows are corrected by (dy, dyaw) instead of the estimate offset (dx, dy)", batch=9),  # noqa: E501
    Mutant(name="b9-pg-soft-rho-not-reciprocal", files=("pg/soft.py",),
           before="self._rho = np.full(self.rows, 1.0 / self.weight)",
           after="self._rho = np.full(self.rows, self.weight)",
           tests=("tests/test_pg_soft.py",),
           why="daqp gets the weight itself as the per-row reciprocal weight: softened rows become "
               "almost free and the softened solution differs from the slack formulation", batch=9),
    Mutant(name="b9-pg-soft-violation-ignores-lower", files=("pg/soft.py",),
           before="return float(max(0.0, np.max(values - upper[hard]), np.max(lower[hard] - values)))",
           after="return float(max(0.0, np.max(values - upper[hard])))",
           tests=("tests/test_pg_soft.py",),
           why="hard_row_violation ignores rows below their lower bound, so a daqp solution violating a "
               "hard lower bound is accepted", batch=9),
    Mutant(name="b9-pg-result-sample-subsegment-prepended", files=("pg/result.py",),
           before="return np.append(self.subsegment, last).astype(int)",
           after="return np.append(last, self.subsegment).astype(int)",
           tests=("tests/test_pg_result.py",),
           why="sample_subsegment is shifted by one sample (the last value is put first)", batch=9),
    Mutant(name="b9-pg-noise-repeated-kind-accepted", files=("pg/noise.py",),
           before="if len(set(kinds)) != len(kinds):",
           after="if len(set(kinds)) > len(kinds):",
           tests=("tests/test_pg_noise.py",),
           why="a NoiseModel with two components of the same kind is accepted instead of raising "
               "InputError (the streams and memories keyed by kind then collide)", batch=9),
    Mutant(name="b9-pg-records-record-off-by-one", files=("pg/records.py",),
           before="return record_from_row(self.rows[index])",
           after="return record_from_row(self.rows[index - 1])",
           tests=("tests/test_pg_records.py",),
           why="IterationLog.record(i) returns the row before i (the default gives the second-to-last)", batch=9),  # noqa: E501
    # -------------------------------------------------------------- core metrics (7)
    Mutant(name="b9-metrics-en-route-or", files=("core/metrics.py",),
           before="if episode[0] >= first_liftoff - 1e-9 and episode[1] <= final_landing + 1e-9]",
           after="if episode[0] >= first_liftoff - 1e-9 or episode[1] <= final_landing + 1e-9]",
           tests=("tests/test_metrics.py",),
           why="in_place_rotations_en_route counts the alignment turns at the start and at the goal", batch=9),  # noqa: E501
    Mutant(name="b9-metrics-walking-time-column", files=("core/metrics.py",),
           before='"walking_time_s": float(com[-1, 0]),',
           after='"walking_time_s": float(com[-1, 1]),',
           tests=("tests/test_metrics.py",),
           why="walking_time_s is the final CoM x coordinate instead of the time of the last sample", batch=9),  # noqa: E501
    Mutant(name="b9-statistics-judge-partly-or", files=("core/statistics.py",),
           before="elif improved and not worse:",
           after="elif improved or not worse:",
           tests=("tests/test_statistics.py",),
           why="a claim with no improved and no worsened metric is judged 'partly holds' instead of "
               "'does not hold'", batch=9),
    Mutant(name="b9-statistics-ties-no-abs", files=("core/statistics.py",),
           before="ties=int(np.sum(np.abs(difference) <= TIE_TOLERANCE)),",
           after="ties=int(np.sum(difference <= TIE_TOLERANCE)),",
           tests=("tests/test_statistics.py",),
           why="every seed where B is lower than A is also counted as a tie (wins + losses + ties > n)", batch=9),  # noqa: E501
    Mutant(name="b9-walk-result-goal-is-start", files=("core/walk_result.py",),
           before="return self.plan.goal",
           after="return self.plan.start",
           tests=("tests/test_pipeline.py",),
           why="Walk.goal returns the plan's start pose", batch=9),
    Mutant(name="b9-verification-failed-skips-collided", files=("core/verification.py",),
           before="failed = [outcome for outcome in OUTCOMES[:-1] if reasons[outcome]]",
           after="failed = [outcome for outcome in OUTCOMES[1:] if reasons[outcome]]",
           tests=("tests/test_verification.py",),
           why="collisions never decide the outcome (a walk whose soles hit an obstacle is 'reached' "
               "and its collision reasons are dropped)", batch=9),
    Mutant(name="b9-claim-metrics-reversals-equal-signs", files=("core/claim_metrics.py",),
           before="reversals += sum(a != b for a, b in zip(signs, signs[1:], strict=False))",
           after="reversals += sum(a == b for a, b in zip(signs, signs[1:], strict=False))",
           tests=("tests/test_claim_metrics.py",),
           why="increment_reversals counts successive swings turning the same way instead of reversals", batch=9),  # noqa: E501
]

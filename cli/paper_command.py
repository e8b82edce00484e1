"""``visiwalk paper``: the three experiments of Garcia et al. 2013, Section V.

The experiments, their metrics, the paired statistics and the verdict are
:mod:`visiwalk.experiments`; this command runs them with a progress bar and
writes ``metrics.json`` (every walk's metrics, the summaries, the paired
comparisons and the verdict), ``metrics.md``, every walk as
``runs/<experiment>-<seed>.json`` (the walk schema, so anyone can recompute
the metrics), and the paper's figures: ``fig1-noiseless.png``,
``fig4-nonholonomic.png`` (zoom near the goal), ``fig5-velocities.png``
((2) and (3) of one seed, robot frame) and ``fig6-lateral.png`` (zoom near
the locus). ``--sensitivity`` also runs the settings of
:data:`visiwalk.experiments.SENSITIVITY_SETTINGS` and writes ``sensitivity.md``.
"""

from __future__ import annotations

import argparse
import itertools
import logging
import time

from visiwalk.cli.common import add_setting_arguments, settings_from_arguments
from visiwalk.cli.folders import add_force_argument, prepare_output_folder
from visiwalk.cli.progress import progress_bar
from visiwalk.errors import InputError
from visiwalk.experiments import (
    LATERAL,
    NOISELESS,
    NONHOLONOMIC,
    SENSITIVITY_SETTINGS,
    PaperResults,
    forget_walks,
    kept_walk,
    paper_settings,
    representative_seed,
    run_paper,
    sensitivity,
    sensitivity_table,
)
from visiwalk.output import figure_bytes, json_bytes, write_files

logger = logging.getLogger("visiwalk.cli.paper")

#: What the workers import to draw the figures (:func:`render_figure_on_worker`).
FIGURE_MODULES = ("matplotlib.figure", "matplotlib.backends.backend_agg", "visiwalk.cli.paper_plot")


def register(subparsers) -> None:
    """Add the ``paper`` subcommand."""
    parser = subparsers.add_parser(
        "paper",
        help="reproduce the three experiments of Garcia et al. 2013, Section V",
        description=(
            "Run the paper's experiments on the shipped scene (start (0.5, 2.5), landmark (0, 0), "
            "goal (-3, 0)): (1) no noise, (2) noise, non-holonomic, (3) the same noise and seeds with "
            "lateral motion near the rotation locus. Default noise: the robot slides (true CoM pushed "
            "1 cm per 0.1 s tick) and its localisation is noisy (0.2 m / 10 deg on the estimate). "
            "Writes metrics.json, metrics.md, runs/*.json and the paper's figures 1, 4, 5, 6."
        ),
        epilog=("examples:\n  visiwalk paper -o paper --seeds 20\n"
                "  visiwalk paper -o paper-tick --noise tick --lateral-width 0.3   # visiwalk 0.1's setting\n"
                "  visiwalk paper -o paper --seeds 20 --sensitivity"),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("-o", "--output", default="visiwalk-paper", metavar="DIR",
                        help="output folder (default ./visiwalk-paper)")
    add_force_argument(parser)
    parser.add_argument("--seeds", type=int, default=20, metavar="N",
                        help="noise seeds for experiments 2 and 3 (default 20)")
    parser.add_argument("--sensitivity", action="store_true",
                        help=f"also run {len(SENSITIVITY_SETTINGS)} other settings and write sensitivity.md")
    add_setting_arguments(parser, paper_settings(), "tick,drift")
    parser.add_argument("--workers", type=int, default=None, metavar="N",
                        help="run the walks on the Dask campaign engine with N local worker processes "
                             "(default: one per CPU; 1: one by one in this process, no cluster; the "
                             "numbers are the same)")
    parser.add_argument("--scheduler", default=None, metavar="ADDRESS",
                        help="run the walks on an existing Dask scheduler (tcp://host:8786)")
    parser.add_argument("--robot", default=None, metavar="NAME|FILE",
                        help="robot profile (biped, talos, a profile YAML) whose walking values drive "
                             "the MPC")
    parser.add_argument("--wholebody", action="store_true",
                        help="check every walk on the robot's whole-body model (table rows: infeasible "
                             "samples, landmark in the camera FOV in 3-D)")
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Run the experiments and write figures, tables and every walk."""
    from contextlib import nullcontext

    from visiwalk.campaign_engine import (
        default_workers,
        finish_closing,
        import_in_background,
        open_cluster,
        prepare_local_workers,
    )
    from visiwalk.cli.campaign_command import quiet_cluster_logs

    if not 1 <= args.seeds <= 1000:
        raise InputError(f"--seeds must be in [1, 1000], got {args.seeds}")
    if args.workers is not None and not 1 <= args.workers <= 256:
        raise InputError(f"--workers must be in [1, 256], got {args.workers}")
    workers = default_workers() if args.workers is None else args.workers
    if args.scheduler is None and workers > 1:
        # the workers' fork server imports visiwalk and matplotlib while this process gets ready
        prepare_local_workers(preload=FIGURE_MODULES)
    setting = settings_from_arguments(args, paper_settings(robot=args.robot, wholebody=args.wholebody))
    output = prepare_output_folder(args.output, force=args.force)
    prepare_output_folder(str(output / "runs"), force=True)
    walks_total = (1 + 2 * args.seeds) * (1 + (len(SENSITIVITY_SETTINGS) if args.sensitivity else 0))
    engine = args.scheduler is not None or workers > 1
    if engine:
        quiet_cluster_logs(args)
    started = time.perf_counter()
    with progress_bar(not args.quiet) as bars, \
            (open_cluster(args.scheduler, workers, walks_total, background_close=True) if engine
             else nullcontext()) as cluster:
        task = bars.add_task("paper experiments", total=walks_total)
        if engine:
            import_in_background("scipy.stats")  # for the paired statistics, while the workers walk
        # on the engine the walks stay in the workers, which draw the figures (in parallel)
        results = run_paper(seeds=args.seeds, setting=setting, progress=lambda: bars.advance(task),
                            cluster=cluster, keep_walks=engine)
        drawing = _submit_figures(cluster, results) if engine else None
        rows = (sensitivity(args.seeds, progress=lambda: bars.advance(task), cluster=cluster)
                if args.sensitivity else None)
        where = f"on {cluster.worker_count} workers" if engine else "in this process"
        logger.info("stage walks: %d walks %s, %.2f s", walks_total, where, time.perf_counter() - started)
        started = time.perf_counter()
        table = results.table()
        files = [(output / "metrics.json", json_bytes(results.to_json())),
                 (output / "metrics.md", table.encode())]
        files += [(output / "runs" / f"{key}-{seed}.json", data) for key, seed, data in results.run_files()]
        if rows is not None:
            files.append((output / "sensitivity.md", sensitivity_table(rows).encode()))
        if engine:  # the tables and runs are written while the workers draw the figures
            drawn = ((output / name, future.result()) for name, future in drawing)
            write_files(itertools.chain(files, drawn))
            cluster.broadcast(forget_walks, [task.key for _, task in results.places.values()])
            figures = len(drawing)
    if not engine:
        drawn = [(output / name, render_figure(results.map, name, spec, [results.walk(*run) for run in runs]))
                 for name, spec, runs in figure_specs(results)]
        write_files([*files, *drawn])
        figures = len(drawn)
    logger.info("stage figures, tables and write: %d files, %.2f s", len(files) + figures,
                time.perf_counter() - started)
    finish_closing()  # the cluster closed meanwhile
    print(table)
    if rows is not None:
        print(sensitivity_table(rows))
    print(f"wrote {output / 'metrics.json'}, {output / 'metrics.md'}, {len(files) - 2 - (rows is not None)} "
          f"walk files and {figures} figures")
    return 0


def figure_specs(results: PaperResults) -> list[tuple[str, dict, list[tuple[str, int]]]]:
    """The paper's figures: ``(file name, drawing options, walks drawn)``, walks as ``(experiment, seed)``.

    Fig. 1 draws the noiseless walk; Fig. 4, 5 and 6 the walks (2) and (3) of
    the seed :func:`visiwalk.experiments.representative_seed` chooses.
    """
    chosen = {experiment.key: experiment for experiment in results.experiments()}
    seed = representative_seed(results.runs)
    note = f"\nseed {seed} (median paired difference of in-place rotations)"
    velocity_title = ("Fig. 5: CoM velocity in the robot (trunk) frame and trunk yaw rate, noise "
                      + results.setting.noise_label())
    top = {NOISELESS: ("Fig. 1: ", False, "locus", ""), NONHOLONOMIC: ("Fig. 4: ", False, "goal", note),
           LATERAL: ("Fig. 6: ", True, "locus", note)}
    specs = {key: {"title": prefix + chosen[key].title + extra, "lateral": lateral, "zoom": zoom}
             for key, (prefix, lateral, zoom, extra) in top.items()}
    velocities = {"title": velocity_title + note, "labels": ["(2) non-holonomic", "(3) lateral"]}
    return [
        ("fig1-noiseless.png", specs[NOISELESS], [(NOISELESS, 0)]),
        ("fig4-nonholonomic.png", specs[NONHOLONOMIC], [(NONHOLONOMIC, seed)]),
        ("fig5-velocities.png", velocities, [(NONHOLONOMIC, seed), (LATERAL, seed)]),
        ("fig6-lateral.png", specs[LATERAL], [(LATERAL, seed)]),
    ]


def render_figure(world, name: str, spec: dict, walks) -> bytes:
    """One figure of :func:`figure_specs` as the bytes of file ``name`` (a top view, or the velocities)."""
    from visiwalk.cli.paper_plot import robot_frame_velocity_figure, top_view_figure

    if "labels" in spec:
        figure = robot_frame_velocity_figure(list(zip(spec["labels"], walks, strict=True)),
                                             title=spec["title"])
    else:
        figure = top_view_figure(world, walks[0], title=spec["title"], lateral=spec["lateral"],
                                 zoom=spec["zoom"])
    return figure_bytes(figure, name)


def render_figure_on_worker(map_path: str, name: str, spec: dict, *walks) -> bytes:
    """:func:`render_figure` in a campaign worker, on its copy of the map."""
    from visiwalk.campaign_engine import worker_map

    return render_figure(worker_map(map_path), name, spec, walks)


#: Relative drawing cost of a figure (CPU, measured: ~0.7 s, ~0.45 s, ~0.23 s): a top view with its
#: inset and the lateral band, one without the band, the velocity panels.
_LATERAL_VIEW_COST, _TOP_VIEW_COST, _VELOCITIES_COST = 3.0, 2.0, 1.0


def _figure_cost(spec: dict) -> float:
    if "labels" in spec:
        return _VELOCITIES_COST
    return _LATERAL_VIEW_COST if spec["lateral"] else _TOP_VIEW_COST


def _submit_figures(cluster, results: PaperResults) -> list:
    """Draw the figures on the workers, balanced; ``(file name, future of its bytes)`` in spec order.

    Each walk is handed out by the worker that keeps it; the figures go to
    the least loaded worker, costliest first (a tie: the one holding the
    walk), and Dask moves a walk to another worker when needed (~7 MB).
    """
    specs = figure_specs(results)
    walks = {}
    for _, _, wanted in specs:
        for place in wanted:
            if place not in walks:
                worker, task = results.places[place]
                walks[place] = cluster.submit(kept_walk, task, worker=worker)
    load = dict.fromkeys(cluster.worker_addresses, 0.0)
    placed = {}
    costs = [(_figure_cost(spec), index) for index, (_, spec, _) in enumerate(specs)]
    for cost, index in sorted(costs, key=lambda item: -item[0]):
        holder = results.places[specs[index][2][0]][0]
        worker = min(load, key=lambda address: (load[address], address != holder)) if load else None
        if worker is not None:
            load[worker] += cost
        placed[index] = worker
    return [(name, cluster.submit(render_figure_on_worker, str(results.map.source), name, spec,
                                  *(walks[place] for place in wanted), worker=placed[index]))
            for index, (name, spec, wanted) in enumerate(specs)]

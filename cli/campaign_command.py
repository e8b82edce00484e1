"""``visiwalk campaign SPEC -o DIR``: many walks on Dask distributed (thin layer over visiwalk.campaign)."""

from __future__ import annotations

import argparse

from visiwalk.errors import InputError

EPILOG = """examples:
  visiwalk campaign docs/campaign-example.yaml -o campaign
  visiwalk campaign spec.yaml -o campaign --workers 2
  # on an existing cluster (one scheduler, any number of workers, same visiwalk install;
  # rows come back to this command, the workers write only their own caches):
  dask scheduler --port 8786 &
  dask worker tcp://127.0.0.1:8786 --nworkers 2 --nthreads 1 &
  visiwalk campaign spec.yaml -o campaign --scheduler tcp://127.0.0.1:8786

A re-run with the same -o folder skips the runs already finished (DIR/rows/*.json),
so an interrupted campaign resumes where it stopped."""


def register(subparsers) -> None:
    """Add the ``campaign`` subcommand."""
    parser = subparsers.add_parser(
        "campaign",
        help="run a campaign of walks (maps x queries x noise x seeds x settings) on Dask",
        description=(
            "Expand a campaign file (schema visiwalk/schemas/campaign.schema.json) into one walk per "
            "combination, run them on a Dask cluster and write DIR/runs.parquet (one row per run: "
            "settings and metrics), DIR/summary.md and DIR/summary.json (per swept setting, with "
            "paired statistics) and, if the campaign asks, DIR/walks/*.json."
        ),
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("spec", metavar="SPEC", help="campaign file (.yaml, .yml or .json)")
    parser.add_argument("-o", "--output", required=True, metavar="DIR",
                        help="output folder (created; an existing one is resumed)")
    parser.add_argument("--scheduler", metavar="ADDRESS",
                        help="address of a running Dask scheduler (default: a local cluster)")
    parser.add_argument("--workers", type=int, metavar="N",
                        help="worker processes of the local cluster (default: one per CPU; 1: the walks "
                             "run one by one in this process, no cluster)")
    parser.set_defaults(handler=run)


def quiet_cluster_logs(args: argparse.Namespace) -> None:
    """Dask's own INFO lines only with ``-vv`` (set after its import, which configures them)."""
    import logging

    import distributed  # noqa: F401 (its import sets the levels of its loggers)

    if (getattr(args, "verbose", 0) or 0) < 2:
        for name in ("distributed", "dask"):
            logging.getLogger(name).setLevel(logging.WARNING)


def run(args: argparse.Namespace) -> int:
    """Run the campaign; exit code 0, or raise."""
    from pathlib import Path

    from visiwalk.campaign import finish_closing, finished_rows, load_campaign, open_cluster, run_campaign
    from visiwalk.campaign_engine import Cluster, default_workers, import_in_background, prepare_local_workers
    from visiwalk.cli.progress import progress_bar

    if args.workers is not None and args.workers < 1:
        raise InputError(f"--workers must be >= 1, got {args.workers}")
    if args.workers is not None and args.scheduler:
        raise InputError("give --workers (local cluster) or --scheduler (existing cluster), not both")
    output = Path(args.output)
    if output.exists() and not output.is_dir():
        raise InputError(f"-o {output}: exists and is not a folder")
    if not output.parent.is_dir():
        raise InputError(f"-o {output}: folder {output.parent} does not exist")
    if args.scheduler is None and (args.workers or default_workers()) > 1:
        prepare_local_workers()  # the workers' fork server imports while the campaign file is read
    campaign = load_campaign(args.spec)
    quiet_cluster_logs(args)
    pending = len(campaign.tasks) - len(finished_rows(output, campaign.tasks))
    # the cluster closes in the background while the table and summary are written
    with progress_bar(not args.quiet) as progress, \
            open_cluster(args.scheduler, args.workers, pending, background_close=True) as cluster:
        bar = progress.add_task(f"campaign {campaign.name}", total=len(campaign.tasks))
        if isinstance(cluster, Cluster) and pending:
            import_in_background("scipy.stats", "pyarrow.parquet")  # for the summary, while the workers walk

        def advance(row: dict, done: int, total: int) -> None:
            progress.update(bar, completed=done)

        report = run_campaign(campaign, output, on_result=advance, cluster=cluster)
    statuses = {}
    for row in report.rows:
        statuses[row["status"]] = statuses.get(row["status"], 0) + 1
    if not args.quiet:
        print(f"campaign {campaign.name}: {len(report.rows)} runs ({report.computed} run now on "
              f"{report.workers} workers, {report.skipped} already finished) in {report.wall_s:.1f} s; "
              + ", ".join(f"{count} {status}" for status, count in sorted(statuses.items()))
              + f"; wrote {output / 'runs.parquet'}, {output / 'summary.md'}")
    finish_closing()
    return 0

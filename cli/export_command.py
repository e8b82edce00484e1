"""``visiwalk export``: a walk JSON as a ROS 2 bag (MCAP) or as StepTarget / IHMC footstep lists."""

from __future__ import annotations

import argparse

from visiwalk.cli.output import check_output_path
from visiwalk.output import json_bytes, write_file

EXAMPLES = """examples:
  visiwalk walk maps/examples/office_from_grid.yaml --query diagonal -o walk.json
  visiwalk export walk.json --format rosbag2 -o walk_bag      # then: ros2 bag play walk_bag, or Foxglove
  visiwalk export walk.json --format steps -o steps.json

The bag (MCAP storage, standard messages only) holds the CoM (PoseStamped and a Path), CoP,
footsteps (PoseArray), soles, FOV cone and map as MarkerArrays, and the occupancy grid when the map
has one, stamped with the walk's times. See docs/ros.md."""


def register(subparsers) -> None:
    """Add the ``export`` subcommand."""
    parser = subparsers.add_parser(
        "export",
        help="write a walk as a ROS 2 bag (MCAP) or as StepTarget / IHMC footstep lists",
        description="Convert a walk JSON (visiwalk walk or pg) for ROS tools. No ROS installation needed.",
        epilog=EXAMPLES,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("walk", metavar="WALK", help="walk file (.json) written by visiwalk walk or pg")
    parser.add_argument("--format", required=True, choices=("rosbag2", "steps"),
                        help="rosbag2: a bag folder (MCAP); steps: a JSON of footstep lists")
    parser.add_argument("--map", metavar="MAP", help="the walk's map (default: the one the walk names)")
    parser.add_argument("-o", "--output", required=True, metavar="OUT",
                        help="bag folder to create (rosbag2) or .json file (steps)")
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Read the walk, write the bag or the steps file."""
    from visiwalk.cli.walk_source import read_walk

    if args.format == "steps":
        check_output_path(args.output, (".json",), "the steps file")
        from visiwalk.cli.steps import steps_document

        walk = read_walk(args.walk, map_path=args.map)
        document = steps_document(walk.footsteps)
        write_file(args.output, json_bytes(document))
        print(f"wrote {args.output}: {len(document['step_targets']['steps'])} step targets, "
              f"{len(document['ihmc']['footstep_data_list'])} IHMC footsteps")
        return 0
    from visiwalk.cli.rosbag_export import write_rosbag

    walk = read_walk(args.walk, map_path=args.map)
    counts = write_rosbag(walk, args.output)
    print(f"wrote {args.output} (ROS 2 bag, MCAP): {sum(counts.values())} messages on {len(counts)} topics")
    for topic, count in sorted(counts.items()):
        print(f"  {topic:<26} {count}")
    return 0

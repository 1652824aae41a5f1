"""``curvitrack import-bag``: one pose topic of a ROS 1 / ROS 2 bag or MCAP file -> a pose log.

See docs/ros.md.
"""

from __future__ import annotations

from pathlib import Path

import click


@click.command("import-bag")
@click.argument("bag", type=click.Path(path_type=Path))
@click.option(
    "--topic",
    required=True,
    help="PoseStamped, PoseWithCovarianceStamped, Odometry or TransformStamped topic, "
    "e.g. /deck_pose.",
)
@click.option(
    "--out",
    "-o",
    type=click.Path(dir_okay=False, path_type=Path),
    default=None,
    help="Output pose log CSV [default: BAG's name with the topic, .csv].",
)
def import_bag(bag: Path, topic: str, out: Path | None) -> None:
    """Convert TOPIC of BAG (.bag, ROS 2 bag folder, .db3 or .mcap) to a pose log
    t,x,y,z,heading,t_received: the header stamp [s], the position [m] and the orientation's
    yaw [rad] in the bag's world frame, and the record time [s]."""
    from curvitrack.io.bags import read_bag_poses
    from curvitrack.io.files import check_output_file
    from curvitrack.io.poselog import write_pose_log

    if out is None:
        out = bag.with_name(f"{bag.stem}{topic.replace('/', '_')}.csv")
    check_output_file(out)
    log = read_bag_poses(bag, topic)
    path = write_pose_log(out, log)
    dropped = f"; {log.skipped.summary()}" if log.skipped.total else ""
    click.echo(f"{len(log)} poses from {topic}: {path}{dropped}")

"""``bag_record DIR PREFIX [rosbag record arguments...]``: rosbag's recorder writing
``DIR/PREFIX_<date>.bag``, the folder made first (the recorder does not make it and stops
with "Error opening file"). ``~`` in DIR is the user's home. The process becomes the
recorder (exec), so roslaunch's SIGINT closes the bag as it closes rosbag's own node."""

import os
import sys
from pathlib import Path


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if len(argv) < 2 or argv[0].startswith("-"):
        print("usage: bag_record DIR PREFIX [rosbag record arguments...]", file=sys.stderr)
        return 2
    folder = Path(os.path.expanduser(argv[0]))
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        print("bag_record: cannot make %s: %s" % (folder, exc), file=sys.stderr)
        return 2
    from roslib.packages import find_node

    found = find_node("rosbag", "record")
    if not found:
        print("bag_record: rosbag's record executable was not found (is rosbag installed?)", file=sys.stderr)
        return 2
    os.execv(found[0], [found[0], "-o", str(folder / argv[1])] + argv[2:])
    return 0  # not reached

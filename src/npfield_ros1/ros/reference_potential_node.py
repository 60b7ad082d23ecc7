"""Publishes the reference footprint potential of the current map, for RViz and checks.

Subscribes ``map`` (nav_msgs/OccupancyGrid), publishes ``~potential`` (OccupancyGrid,
latched, values round(100 * J) at ``~resolution``), ``~rejected`` (std_msgs/UInt32,
latched count of refused maps: malformed, in another frame than ``~frame``, or over
``~max_cells`` at ``~resolution``) and ``/diagnostics`` (1 Hz: OK waiting for a map or
publishing, WARN when the last map was refused: the potential shown is an older map's).
"""

import math
from dataclasses import dataclass

import cv2
import numpy as np
import rospy
from diagnostic_msgs.msg import DiagnosticStatus
from nav_msgs.msg import OccupancyGrid

from npfield_ros1.config import ConfigError
from npfield_ros1.geometry import load_footprints
from npfield_ros1.geometry.polygon import DEFAULT_FOOTPRINTS
from npfield_ros1.maps import MapError, resample
from npfield_ros1.potential import PotentialConfig, PotentialError, potential_field
from npfield_ros1.ros.conversions import grid_from_msg, msg_from_grid
from npfield_ros1.ros.errors import RosInterfaceError
from npfield_ros1.ros.node import Rejections, diagnostics, publish, run


@dataclass
class ReferencePotentialConfig:
    """Parameters of the reference_potential node (private namespace)."""

    footprints_file: str = DEFAULT_FOOTPRINTS  # the package's footprints
    footprint: str = "husky_folded"  # the arm folded is the driving configuration
    heading: float = 0.0  # rad, robot heading the field is evaluated for
    resolution: float = 0.1  # m, the models' cell size: J's slope is per cell
    potential: PotentialConfig = PotentialConfig()
    frame: str = "map"  # the frame maps must come in: a potential in another frame would be misplaced
    # A 400 m x 400 m map at 0.1 m; the field takes about 36 bytes a cell (0.6 GB, seconds
    # of CPU here): a map beyond it is a wrong resolution or the wrong topic, not a floor.
    max_cells: int = 16_000_000

    def __post_init__(self):
        if not (math.isfinite(self.heading) and self.resolution > 0):
            raise ConfigError("~heading must be finite and ~resolution positive")
        if not self.max_cells >= 1:
            raise ConfigError("~max_cells must be >= 1")
        if not self.frame:
            raise ConfigError("~frame must name the map frame")


class ReferencePotentialNode:
    def __init__(self, cfg: ReferencePotentialConfig):
        self.cfg = cfg
        fps = load_footprints(cfg.footprints_file)
        if cfg.footprint not in fps:
            raise ConfigError("~footprint: %r not in %s (known: %s)" % (cfg.footprint, cfg.footprints_file, ", ".join(fps)))
        self.polygon = fps[cfg.footprint].polygon
        self.pub = rospy.Publisher("~potential", OccupancyGrid, queue_size=1, latch=True)
        self.reject = Rejections("reference_potential")
        self.map_topic = rospy.resolve_name("map")  # before subscribing: a latched map can arrive at once
        self.published, self.last_error, self.shape = 0, None, None
        self.diag, self.diag_timer = diagnostics(rospy.get_name(), "reference potential", self.on_diagnostics)
        self.sub = rospy.Subscriber(self.map_topic, OccupancyGrid, self.on_map, queue_size=1)

    def on_map(self, msg: OccupancyGrid):
        try:
            if msg.header.frame_id != self.cfg.frame:
                raise RosInterfaceError("%s: frame %r, expected %r (~frame)" % (self.map_topic,
                                                                               msg.header.frame_id, self.cfg.frame))
            gmap = resample(grid_from_msg(msg, self.map_topic), self.cfg.resolution, self.cfg.max_cells)
            field = potential_field(gmap.data, gmap.resolution, self.polygon, self.cfg.heading, self.cfg.potential)
        except (RosInterfaceError, MapError, PotentialError, cv2.error) as exc:
            self.last_error = str(exc).strip().splitlines()[-1] if str(exc).strip() else type(exc).__name__
            self.reject("rejected map on %s: %s" % (self.map_topic, self.last_error))
            return
        values = np.rint(field * 100.0).astype(np.int8)
        publish(self.pub, msg_from_grid(values, gmap.resolution, gmap.origin, msg.header.frame_id, msg.header.stamp))
        self.published, self.last_error = self.published + 1, None
        self.shape = gmap.shape

    def on_diagnostics(self, stat):
        if self.last_error is not None:
            stat.summary(DiagnosticStatus.WARN, "last map refused (%s)%s" % (
                self.last_error, ": the potential shown is an older map's" if self.published else ""))
        elif self.published:
            stat.summary(DiagnosticStatus.OK, "potential of a %d x %d map at %g m" % (self.shape[0], self.shape[1],
                                                                                     self.cfg.resolution))
        else:  # idle: nothing to show yet is not a fault
            stat.summary(DiagnosticStatus.OK, "waiting for a map on %s" % self.map_topic)
        stat.add("maps published", str(self.published))
        stat.add("maps refused", str(self.reject.count))
        return stat


def main():
    return run("reference_potential", ReferencePotentialConfig, ReferencePotentialNode)

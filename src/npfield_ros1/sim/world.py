"""The simulated Husky world: a static map, scripted walkers, a diff-drive base that
executes velocity commands within the Husky controller's limits, wheel odometry with
drift, a 2D laser and ground truth (collision flag, clearance).

Frames (REP 105): the world is the ``map`` frame; the odometry integrates in ``odom``;
``map -> odom`` is whatever makes ``map -> base_link`` the true pose.
Times are seconds since the world started; poses (x, y, yaw) [m, m, rad].
"""

import math
from dataclasses import dataclass, field
from typing import List, Optional

import numpy as np

from npfield_ros1.config import ConfigError
from npfield_ros1.geometry import ObstacleSet, load_footprints, transform_points
from npfield_ros1.geometry.polygon import DEFAULT_FOOTPRINTS
from npfield_ros1.husky import HuskyShim, HuskyShimConfig
from npfield_ros1.maps import GridMap, city_map, load_map, office_map
from npfield_ros1.potential import min_sdf_under_footprint, occupancy_mask, sdf_cells
from npfield_ros1.sim.laser import LaserConfig, scan
from npfield_ros1.sim.walkers import Walker, WalkerConfig

GENERATORS = ("office", "city", "empty")


@dataclass
class WorldMapConfig:
    file: str = ""  # MovingAI .map, map_server .yaml or image; empty: use the generator
    generator: str = "office"  # office | city | empty (0.5 m walls around an open floor)
    seed: int = 0  # generator seed
    size: float = 12.8  # m, generated maps are square
    resolution: float = 0.05  # m/cell of the world (Cartographer's and RTAB-Map's default cell)
    image_resolution: float = 0.05  # m/pixel of a bare image file (intel-lab.png is about 0.05)

    def __post_init__(self):
        if not self.file and self.generator not in GENERATORS:
            raise ConfigError("world.map.generator: %r not one of %s" % (self.generator, ", ".join(GENERATORS)))
        if not (self.size > 0 and self.resolution > 0 and self.image_resolution > 0):
            raise ConfigError("world.map: size and resolutions must be positive")


@dataclass
class OdometryNoiseConfig:
    v_scale: float = 0.01  # relative std of the wheel speed error (slip), per odometry step
    w_scale: float = 0.02  # relative std of the yaw-rate error (skid steering slips more in turns)
    w_bias: float = 0.002  # rad/s constant yaw-rate bias: a slow heading drift for map -> odom to correct
    seed: int = 1

    def __post_init__(self):
        if min(self.v_scale, self.w_scale) < 0:
            raise ConfigError("odometry noise scales must be >= 0")


@dataclass
class WorldConfig:
    map: WorldMapConfig = field(default_factory=WorldMapConfig)  # the static world
    start: List[float] = field(default_factory=lambda: [1.0, 1.0, 0.0])  # map (x, y, yaw) of base_link at t = 0
    footprints_file: str = DEFAULT_FOOTPRINTS  # the package's footprints, shared with the planners
    footprint: str = "husky_folded"  # collision shape of the base
    walkers: List[WalkerConfig] = field(default_factory=list)  # none by default: an empty world is the baseline
    laser: LaserConfig = field(default_factory=LaserConfig)  # the Husky's front 2D laser
    base: HuskyShimConfig = field(default_factory=HuskyShimConfig)  # what husky_velocity_controller enforces
    odometry: OdometryNoiseConfig = field(default_factory=OdometryNoiseConfig)  # wheel odometry error model
    physics_rate: float = 50.0  # Hz, the base controller's loop
    seed: int = 0  # laser noise

    def __post_init__(self):
        if len(self.start) != 3 or not all(math.isfinite(v) for v in self.start):
            raise ConfigError("world.start: expected finite [x, y, yaw], got %r" % (self.start,))
        if not self.physics_rate > 0:
            raise ConfigError("world.physics_rate must be positive")


def build_map(cfg: WorldMapConfig) -> GridMap:
    if cfg.file:
        return load_map(cfg.file, cfg.resolution, cfg.image_resolution)
    if cfg.generator == "empty":
        n = int(round(cfg.size / cfg.resolution))
        k = max(1, int(round(0.5 / cfg.resolution)))
        data = np.zeros((n, n), np.int8)
        data[:k, :] = data[-k:, :] = data[:, :k] = data[:, -k:] = 100
        return GridMap(data, cfg.resolution, name="empty")
    gen = office_map if cfg.generator == "office" else city_map
    return gen(np.random.default_rng(cfg.seed), cfg.size, cfg.resolution)


def compose(a, b):
    """Pose a ∘ b, both (x, y, yaw)."""
    c, s = math.cos(a[2]), math.sin(a[2])
    return (a[0] + c * b[0] - s * b[1], a[1] + s * b[0] + c * b[1], math.atan2(math.sin(a[2] + b[2]), math.cos(a[2] + b[2])))


def inverse(a):
    c, s = math.cos(a[2]), math.sin(a[2])
    return (-c * a[0] - s * a[1], s * a[0] - c * a[1], -a[2])


class SimWorld:
    """Advance with :meth:`step`; read the sensors and the ground truth between steps."""

    def __init__(self, cfg: WorldConfig, grid: Optional[GridMap] = None):
        self.cfg = cfg
        self.grid = grid if grid is not None else build_map(cfg.map)
        fps = load_footprints(cfg.footprints_file)
        if cfg.footprint not in fps:
            raise ConfigError("world.footprint: %r not in %s" % (cfg.footprint, cfg.footprints_file))
        self.footprint = fps[cfg.footprint].polygon
        self.occupied = occupancy_mask(self.grid.data)
        self.sdf = sdf_cells(self.occupied)
        self.walkers = [Walker(w, i + 1) for i, w in enumerate(cfg.walkers)]
        self.base = HuskyShim(cfg.base)
        self.t = 0.0
        self.pose = tuple(float(v) for v in cfg.start)  # true map pose
        self.odom = (0.0, 0.0, 0.0)  # odom-frame pose: odometry starts at the origin, as on the robot
        self.map_to_odom = compose(self.pose, inverse(self.odom))
        self.v = self.w = 0.0  # executed twist [m/s, rad/s]
        self.v_odom = self.w_odom = 0.0  # what the wheel encoders report
        self.collided = False  # touching something now
        self.collisions = 0  # contacts begun since the start
        self.clearance = self._clearance()
        self._rng_laser = np.random.default_rng(cfg.seed)
        self._rng_odom = np.random.default_rng(cfg.odometry.seed)
        if self._static_sdf(self.pose) <= 0:
            raise ConfigError("world.start %r: the footprint overlaps the map" % (list(self.pose),))

    # -- commands and time -------------------------------------------------------------
    def command(self, v: float, w: float) -> bool:
        """A husky_velocity_controller/cmd_vel; False (and zero) when it is not finite."""
        return self.base.on_command(v, w, self.t)

    def obstacles(self, t: Optional[float] = None) -> ObstacleSet:
        t = self.t if t is None else t
        return ObstacleSet([w.obstacle(t) for w in self.walkers])

    def step(self, dt: Optional[float] = None) -> None:
        dt = 1.0 / self.cfg.physics_rate if dt is None else dt
        v, w = self.base.update(self.t + dt)
        x, y, th = self.pose
        if abs(w) < 1e-9:
            nxt = (x + v * dt * math.cos(th), y + v * dt * math.sin(th), th)
        else:
            th1 = th + w * dt
            nxt = (x + v / w * (math.sin(th1) - math.sin(th)), y - v / w * (math.cos(th1) - math.cos(th)), th1)
        nxt = (nxt[0], nxt[1], math.atan2(math.sin(nxt[2]), math.cos(nxt[2])))
        sdf_next = self._static_sdf(nxt)
        hits_wall = sdf_next <= 0
        if hits_wall:
            # The wall stops the base: no motion into it, the wheels spin (odometry keeps counting).
            nxt = self.pose
        self.pose = nxt
        self.v, self.w = (0.0, 0.0) if hits_wall else (v, w)
        n = self.cfg.odometry
        self.v_odom = v * (1.0 + n.v_scale * self._rng_odom.standard_normal())
        self.w_odom = w * (1.0 + n.w_scale * self._rng_odom.standard_normal()) + n.w_bias
        ox, oy, oth = self.odom
        self.odom = (ox + self.v_odom * dt * math.cos(oth + 0.5 * self.w_odom * dt),
                     oy + self.v_odom * dt * math.sin(oth + 0.5 * self.w_odom * dt),
                     math.atan2(math.sin(oth + self.w_odom * dt), math.cos(oth + self.w_odom * dt)))
        self.map_to_odom = compose(self.pose, inverse(self.odom))
        self.t += dt
        self.clearance = self._clearance(None if hits_wall else sdf_next)  # a stopped base stays where it was
        touching = hits_wall or self.clearance <= 0.0
        if touching and not self.collided:
            self.collisions += 1
        self.collided = touching

    # -- sensors and ground truth ------------------------------------------------------
    def scan(self) -> np.ndarray:
        """(B,) laser ranges now, see :func:`npfield_ros1.sim.laser.scan`."""
        # obstacles() already places the walkers at self.t: cast at their t = 0.
        return scan(self.cfg.laser, self.occupied, self.grid.resolution, self.grid.origin, self.pose,
                    self.obstacles().obstacles, 0.0, self._rng_laser)

    def laser_pose(self):
        """Map pose of the laser frame."""
        return compose(self.pose, tuple(self.cfg.laser.mount))

    def _static_sdf(self, pose) -> float:
        local = (pose[0] - self.grid.origin[0], pose[1] - self.grid.origin[1], pose[2])
        return float(min_sdf_under_footprint(self.sdf, self.grid.resolution, self.footprint, [local])[0])

    def _clearance(self, sdf_here: Optional[float] = None) -> float:
        """Footprint to the nearest walker or occupied cell [m] (0: touching); ``sdf_here``:
        the footprint's static SDF at the pose, when the step computed it already."""
        sdf = self._static_sdf(self.pose) if sdf_here is None else sdf_here
        static = max(0.0, sdf * self.grid.resolution)
        robot = transform_points(self.footprint, self.pose)
        # obstacles() already places the walkers at self.t: their t = 0.
        return min(static, float(self.obstacles().footprint_distances(robot[None], [0.0])[0]))

"""Inference API used by the MPC and the nodes.

``NeuralPotential.load(path).encode(submap, footprint, obstacles)`` runs the encoders once
per re-plan and returns a :class:`PotentialContext`; its ``potential(poses)`` gives the
potentials of N poses over the horizon, (N, H), and their exact Jacobian (N, H, 3) (each
model's ``query_jacobian``, written out by hand); ``stage_potential(poses)`` gives pose k
at step k only, (H,) and (H, 3), which is what an MPC stage needs every iteration.

Frames: everything is in the sub-map frame (``_local``): metres from the window's
lower-left corner, 0..S*res. Obstacles are (x, y, heading[, speed]) at the current time;
without a speed they move at the speed of the checkpoint's training data (0.3 m/s).
"""

import math

import numpy as np
import torch

from npfield_ros1.geometry import Footprint, ObstacleConfig, obstacle_cells_batch, validate_polygon
from npfield_ros1.models.checkpoint import load_model
from npfield_ros1.models.features import NO_OBSTACLE
from npfield_ros1.models.errors import ModelError


class NeuralPotential:
    def __init__(self, model, device: str = "cpu", threads: int = 2, max_obstacles: int = 3,
                 obstacle: ObstacleConfig = ObstacleConfig(), meta=None):
        if threads < 1:
            raise ModelError("threads must be >= 1")
        torch.set_num_threads(threads)
        self.model = model.to(device).eval()
        self.device = device
        self.max_obstacles = max_obstacles
        self.obstacle = obstacle  # shape and default speed of obstacles (as in the training data)
        e = model.cfg.encoder
        self.size, self.res = e.submap_size, e.resolution
        self.window = self.size * self.res
        self.horizon = model.cfg.horizon
        self.meta = meta or {}
        self._fp_cache = {}  # polygon bytes -> footprint image
        self._fp_emb_cache = {}  # footprint image bytes -> its embedding (1, F)
        for p in self.model.parameters():
            p.requires_grad_(False)

    @classmethod
    def load(cls, path, device: str = "cpu", threads: int = 2, max_obstacles: int = 3, variant: str = None):
        if device.startswith("cuda") and not torch.cuda.is_available():
            raise ModelError("device %r requested but CUDA is not available" % device)
        model, blob = load_model(path, variant, device)
        cfg = blob.get("dataset", {}).get("obstacle")
        obs = ObstacleConfig(**cfg) if cfg else ObstacleConfig()
        return cls(model, device, threads, max_obstacles, obs, {"path": str(path), "metrics": blob.get("metrics", {}),
                                                                "history": blob.get("history", [])})

    @property
    def variant(self) -> str:
        return self.model.variant

    # -- input checks -------------------------------------------------------------------
    def _submap(self, submap) -> np.ndarray:
        a = np.asarray(submap)
        if a.shape != (self.size, self.size):
            raise ModelError("sub-map must have shape (%d, %d), got %s" % (self.size, self.size, a.shape))
        if not np.issubdtype(a.dtype, np.integer):
            raise ModelError("sub-map must hold integer occupancy values (0..100, -1), got dtype %s" % a.dtype)
        if a.min() < -1 or a.max() > 100:
            raise ModelError("sub-map values must lie in 0..100 or be -1")
        return a.astype(np.int8)

    def _footprint(self, footprint) -> np.ndarray:
        a = np.asarray(footprint)
        if a.ndim == 2 and a.shape[1] == 2 and a.shape[0] != self.size:
            # The robot's polygon is the same every re-plan: rasterise it once.
            key = np.asarray(a, dtype=np.float64).tobytes()
            if key not in self._fp_cache:
                self._fp_cache = {key: Footprint("footprint", validate_polygon(a)).image(self.size, self.res)}
            return self._fp_cache[key]
        if a.shape != (self.size, self.size):
            raise ModelError("footprint image must have shape (%d, %d), got %s" % (self.size, self.size, a.shape))
        if not np.any(a):
            raise ModelError("footprint image is empty")
        return (a != 0).astype(np.uint8)

    def _fp_embedding(self, fp: np.ndarray) -> torch.Tensor:
        """The footprint encoder's output for one image, (1, F): the robot's footprint is the
        same every re-plan, so it is encoded once."""
        key = fp.tobytes()
        if key not in self._fp_emb_cache:
            with torch.no_grad():
                emb = self.model.fp_enc(torch.from_numpy(fp)[None].to(self.device))
            self._fp_emb_cache = {key: emb}
        return self._fp_emb_cache[key]

    def _obstacles(self, obstacles) -> np.ndarray:
        if obstacles is None:
            return np.zeros((0, 4))
        a = np.asarray(obstacles, dtype=np.float64)
        if a.size == 0:
            return np.zeros((0, 4))
        if a.ndim != 2 or a.shape[1] not in (3, 4):
            raise ModelError("obstacles must be (M, 3) [x, y, heading] or (M, 4) [.., speed], got %s" % (a.shape,))
        if not np.all(np.isfinite(a)):
            raise ModelError("obstacle states contain NaN or infinite values")
        if a.shape[1] == 4 and np.any(a[:, 3] < 0):
            raise ModelError("obstacle speeds must be >= 0 m/s (the heading gives the direction)")
        if a.shape[1] == 3:
            a = np.column_stack([a, np.full(len(a), self.obstacle.speed)])
        centre = self.window / 2
        order = np.argsort(np.hypot(a[:, 0] - centre, a[:, 1] - centre))  # M nearest to the robot (window centre)
        return a[order[: self.max_obstacles]]

    def _render(self, submap, obstacles, steps) -> np.ndarray:
        """(len(steps), S, S) frames: the sub-map with every obstacle drawn where constant
        velocity puts it at each step k (geometry.raster, the one the dataset draws its frames with)."""
        out = np.repeat(submap[None], len(steps), axis=0)
        t = np.asarray(steps, dtype=np.float64) * self.obstacle.dt  # (K,) s
        for x, y, th, v in obstacles:
            poses = np.column_stack([x + v * t * math.cos(th), y + v * t * math.sin(th), np.full(len(t), th)])
            kk, rr, cc = obstacle_cells_batch(poses, self.obstacle, self.res, submap.shape)
            out[kk, rr, cc] = 100
        return out

    # -- API ----------------------------------------------------------------------------
    def encode(self, submap, footprint, obstacles=None) -> "PotentialContext":
        """Once per re-plan. submap (S, S) static occupancy; footprint: (S, S) image or (K, 2)
        polygon [m, base_link]; obstacles (M, 3|4) in the sub-map frame at the current time."""
        grid = self._submap(submap)
        fp_emb = self._fp_embedding(self._footprint(footprint))  # (1, F)
        obs = self._obstacles(obstacles)
        dev = self.device
        with torch.no_grad():
            if self.model.dynamic:
                frame = self._render(grid, obs, [0])  # (1, S, S)
                enc = self.model.encode(torch.from_numpy(frame).to(dev), fp_embedding=fp_emb)
                states = obs if len(obs) else np.asarray([NO_OBSTACLE])  # x, y, heading, speed
                states_t = torch.as_tensor(states, dtype=torch.float32, device=dev)  # (M', 4)
            else:
                frames = self._render(grid, obs, range(1, self.horizon + 1))  # (H, S, S)
                # Frames without an obstacle in view are all the static map: encode each
                # distinct frame once (one encode instead of H when no walker is near).
                slot, first, inverse = {}, [], []
                for k, f in enumerate(frames):
                    j = slot.setdefault(f.tobytes(), len(first))
                    if j == len(first):
                        first.append(k)
                    inverse.append(j)
                uniq = frames[first]  # (U, S, S)
                enc_u = self.model.encode(torch.from_numpy(uniq).to(dev), fp_embedding=fp_emb)
                idx = torch.as_tensor(inverse, device=dev)
                enc = {k: v[idx] for k, v in enc_u.items()}  # back to one entry per step: (H, ...)
                states_t = None
        return PotentialContext(self, enc, states_t)


class PotentialContext:
    """Per-re-plan state: encodings and obstacle contexts. Not thread-safe."""

    def __init__(self, owner: NeuralPotential, enc, states):
        self.owner, self.enc, self.states = owner, enc, states
        self.horizon = owner.horizon

    def _poses(self, poses) -> torch.Tensor:
        a = np.asarray(poses, dtype=np.float64)
        if a.ndim != 2 or a.shape[1] != 3:
            raise ModelError("poses must be (N, 3) [x, y, theta], got %s" % (a.shape,))
        if not np.all(np.isfinite(a)):
            raise ModelError("poses contain NaN or infinite values")
        w = self.owner.window
        if np.any(a[:, :2] < 0) or np.any(a[:, :2] > w):
            bad = a[np.argmax(np.any((a[:, :2] < 0) | (a[:, :2] > w), axis=1))]
            raise ModelError("pose %s lies outside the %.1f m window [0, %.1f]^2" % (bad.tolist(), w, w))
        return torch.as_tensor(a, dtype=torch.float32, device=self.owner.device)

    def _all_steps(self, p: torch.Tensor, forward_jacobian: bool = False, stage: bool = False):
        """(N, 3) -> (N, H) summed over obstacle contexts [and the (N, H, 3) Jacobian, by
        the model's forward mode]; with ``stage`` (N = H) pose k at step k only: (H,) [, (H, 3)]."""
        m = self.owner.model
        if not m.dynamic:
            return self._static_steps(p, forward_jacobian)
        if stage:
            call = m.query_stage_jacobian if forward_jacobian else m.query_stage
        else:
            call = m.query_jacobian if forward_jacobian else m.query
        n_obs = self.states.shape[0]
        enc = {k: v.expand(n_obs, *v.shape[1:]) for k, v in self.enc.items()}
        out = call(enc, p[None].expand(n_obs, -1, -1), self.states)  # (M, N, H) [, (M, N, H, 3)]; stage: (M, H) [, (M, H, 3)]
        return tuple(o.sum(0) for o in out) if forward_jacobian else out.sum(0)

    def _static_steps(self, p: torch.Tensor, forward_jacobian: bool = False):
        """StaticMLP: frame k for every pose, (N, H) [and (N, H, 3)]."""
        m = self.owner.model
        call = m.query_jacobian if forward_jacobian else m.query
        out = call(self.enc, p[None].expand(self.horizon, -1, -1))  # (H, N, 1): frame k for every pose
        if forward_jacobian:
            return out[0][..., 0].T, out[1][:, :, 0].transpose(0, 1)  # (N, H), (N, H, 3)
        return out[..., 0].T

    def potential(self, poses, jacobian: bool = True):
        """poses (N, 3) -> values (N, H) [and Jacobian (N, H, 3) w.r.t. (x, y, theta)], float64."""
        p = self._poses(poses)
        with torch.no_grad():
            if not jacobian:
                return self._all_steps(p).double().cpu().numpy()
            y, g = self._all_steps(p, forward_jacobian=True)  # (N, H), (N, H, 3)
        return y.double().cpu().numpy(), g.double().cpu().numpy()

    def stage_potential(self, poses, jacobian: bool = True):
        """poses (H, 3), pose k at step k -> values (H,) [and Jacobian (H, 3)], float64."""
        p = self._poses(poses)
        h = self.horizon
        if p.shape[0] != h:
            raise ModelError("stage_potential needs exactly H = %d poses, got %d" % (h, p.shape[0]))
        m = self.owner.model
        if not m.dynamic:
            with torch.no_grad():
                if not jacobian:
                    return m.query(self.enc, p[:, None, :])[:, 0, 0].double().cpu().numpy()
                y, g = m.query_jacobian(self.enc, p[:, None, :])  # frame k with pose k: (H, 1, 1), (H, 1, 1, 3)
            return y[:, 0, 0].double().cpu().numpy(), g[:, 0, 0].double().cpu().numpy()
        if not jacobian:
            with torch.no_grad():
                return self._all_steps(p, stage=True).double().cpu().numpy()
        if m.stage_jacobian == "forward":
            with torch.no_grad():
                y, g = self._all_steps(p, forward_jacobian=True, stage=True)  # (H,), (H, 3)
            return y.double().cpu().numpy(), g.double().cpu().numpy()
        # One output per pose, so one reverse pass gives the whole Jacobian: for the GPT
        # faster than its forward mode, which pushes three tangents through every token of
        # every pose (README, inference).
        p = p.clone().requires_grad_(True)
        with torch.enable_grad():
            vals = self._all_steps(p, stage=True)  # (H,)
            (g,) = torch.autograd.grad(vals.sum(), p)
        return vals.detach().double().cpu().numpy(), g.double().cpu().numpy()

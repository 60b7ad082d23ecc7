"""NPField-DynamicMLP: current frame + obstacle state + query pose -> H potentials from
parallel heads (one small MLP per horizon step on a shared trunk).

Speed input (``speed_input``): the obstacle's speed v enters as (v - v_ref) in the trunk's
context and as speed offsets (:func:`speed_offsets`: how much farther the query is from
where the obstacle really is than from where it would be at v_ref) in the trunk (at steps
``SPEED_STEPS``) and in each head (at its own step). All are zero at v = v_ref whatever the
weights, and their weights start at zero, so a model grown from a reference-speed
checkpoint starts as exactly that model.
"""

from dataclasses import dataclass, field

import torch
import torch.nn as nn

from npfield_ros1.models.base import PotentialModel, context_split, flat_modules, mlp
from npfield_ros1.models.encoders import EncoderConfig, OccupancyDecoder
from npfield_ros1.models.features import (
    WalkerBox, obstacle_features, obstacle_speed, pose_features, speed_offsets, speed_potentials,
)
from npfield_ros1.models.jacobians import (
    cat_duals, gelu_and_grad, pose_features_dual, probe_features_dual, sequential_dual, sigmoid_dual, speed_offsets_dual,
    speed_potentials_dual,
)

SPEED_STEPS = (2, 5, 10)  # horizon steps whose speed offsets the trunk sees: early, middle, last


@dataclass
class DynamicMLPConfig:
    encoder: EncoderConfig = field(default_factory=EncoderConfig)
    hidden: int = 256  # trunk width
    layers: int = 2  # trunk hidden layers
    head_hidden: int = 64  # width of each per-step head
    horizon: int = 10  # H parallel heads
    speed_input: bool = True  # the obstacle's speed is an input (checkpoints from before: False)
    speed_ref: float = 0.3  # m/s where the speed inputs vanish: the paper's walker, the old behaviour
    dt: float = 0.5  # s between horizon steps (the dataset's), for the speed offsets
    # The walker's potential offsets (:func:`speed_potentials`) into every head and its
    # output (checkpoints from before: False); they need the speed input.
    speed_potentials: bool = True
    walker: WalkerBox = field(default_factory=WalkerBox)  # the dataset's walker (training sets it from the dataset)

    def __post_init__(self):
        if self.speed_potentials and not self.speed_input:
            raise ValueError("speed_potentials needs speed_input")


class ParallelHeads(nn.Module):
    """H independent 2-layer MLPs evaluated as one GEMM; with ``speed`` each head also
    reads one extra input (its step's speed offset) through zero-initialised weights, with
    ``potentials`` two more (its step's walker potential offsets) into its hidden layer and
    straight into its logit."""

    def __init__(self, n_in: int, hidden: int, horizon: int, speed: bool = False, potentials: bool = False):
        super().__init__()
        self.w1 = nn.Parameter(torch.randn(horizon, n_in, hidden) / n_in ** 0.5)
        self.b1 = nn.Parameter(torch.zeros(horizon, hidden))
        self.w2 = nn.Parameter(torch.randn(horizon, hidden) / hidden ** 0.5)
        self.b2 = nn.Parameter(torch.zeros(horizon))
        self.w_speed = nn.Parameter(torch.zeros(horizon, hidden)) if speed else None
        self.w_pot = nn.Parameter(torch.zeros(horizon, 2, hidden)) if potentials else None
        # Direct path: a logit offset of 1 x the logit(J) offset is the exact correction
        # wherever the walker dominates the potential.
        self.out_pot = nn.Parameter(torch.zeros(horizon, 2)) if potentials else None

    def _w1(self):
        """First layers of all heads side by side, (n_in, H * hidden): one GEMM instead of
        einsum's batched one."""
        n_in, hidden = self.w1.shape[1], self.w1.shape[2]
        return self.w1.permute(1, 0, 2).reshape(n_in, -1), hidden

    def _pre(self, x, extra, pot):  # (..., n_in), (..., H) or None, (..., H, 2) or None -> (..., H, hidden)
        w1, hidden = self._w1()
        z = (x @ w1).unflatten(-1, (-1, hidden)) + self.b1
        if extra is not None:
            z = z + extra[..., None] * self.w_speed
        if pot is not None:
            z = z + torch.einsum("...hf,hfd->...hd", pot, self.w_pot)
        return z

    def _out(self, h, pot):  # (..., H, hidden) -> (..., H) logits
        y = (h * self.w2).sum(-1) + self.b2
        return y if pot is None else y + (pot * self.out_pot).sum(-1)

    def forward(self, x, extra=None, pot=None):  # (..., n_in) [, (..., H), (..., H, 2)] -> (..., H)
        h = torch.nn.functional.gelu(self._pre(x, extra, pot))  # (..., H, hidden)
        return self._out(h, pot)

    def dual(self, v, t, extra=None, pot=None):
        """(B, Q, n_in), (B, Q, 3, n_in) [, duals (B, Q, H) and (B, Q, H, 2)] -> (B, Q, H), (B, Q, 3, H)."""
        w1, hidden = self._w1()
        h, dh = gelu_and_grad(self._pre(v, None if extra is None else extra[0], None if pot is None else pot[0]))
        tz = (t @ w1).unflatten(-1, (-1, hidden))  # (B, Q, 3, H, hidden)
        if extra is not None:
            tz = tz + extra[1][..., None] * self.w_speed
        if pot is not None:
            tz = tz + torch.einsum("bqchf,hfd->bqchd", pot[1], self.w_pot)
        th = tz * dh.unsqueeze(2)
        ty = (th * self.w2).sum(-1)
        if pot is not None:
            ty = ty + (pot[1] * self.out_pot).sum(-1)
        return self._out(h, None if pot is None else pot[0]), ty

    # Stage evaluation (an MPC stage reads pose k at step k only): row k of the input goes
    # through head k alone, 1/H of the work of every head on every row.
    def _pre_diagonal(self, x, extra, pot):  # (B, H, n_in), (B, H) or None, (B, H, 2) or None -> (B, H, hidden)
        z = (x.transpose(0, 1) @ self.w1).transpose(0, 1) + self.b1  # head k's first layer on row k
        if extra is not None:
            z = z + extra[..., None] * self.w_speed
        if pot is not None:
            z = z + torch.einsum("bhf,hfd->bhd", pot, self.w_pot)
        return z

    def diagonal(self, x, extra=None, pot=None):  # (B, H, n_in) [, (B, H), (B, H, 2)] -> (B, H)
        h = torch.nn.functional.gelu(self._pre_diagonal(x, extra, pot))
        return self._out(h, pot)

    def diagonal_dual(self, v, t, extra=None, pot=None):
        """(B, H, n_in), (B, H, 3, n_in) [, duals (B, H), (B, H, 3) and (B, H, 2), (B, H, 3, 2)] -> (B, H), (B, H, 3)."""
        h, dh = gelu_and_grad(self._pre_diagonal(v, None if extra is None else extra[0], None if pot is None else pot[0]))
        tz = (t.transpose(0, 1) @ self.w1[:, None]).transpose(0, 1)  # (B, H, 3, hidden): head k's first layer on row k
        if extra is not None:
            tz = tz + extra[1][..., None] * self.w_speed[:, None, :]
        if pot is not None:
            tz = tz + torch.einsum("bhcf,hfd->bhcd", pot[1], self.w_pot)
        th = tz * dh.unsqueeze(2)
        ty = (th * self.w2[:, None, :]).sum(-1)
        if pot is not None:
            ty = ty + (pot[1] * self.out_pot[:, None, :]).sum(-1)
        return self._out(h, None if pot is None else pot[0]), ty


class DynamicMLP(PotentialModel):
    variant = "dynamic_mlp"
    dynamic = True  # consumes the k = 0 frame and the obstacle state
    stage_jacobian = "forward"  # how the inference API differentiates pose k at step k (README, inference)

    def __init__(self, cfg: DynamicMLPConfig):
        super().__init__(cfg)
        e = cfg.encoder
        self.decoder = OccupancyDecoder(e.map_embed, e.submap_size)
        # + obstacle (4) + robot-minus-obstacle offset in the obstacle's frame and its length (3)
        n_in = e.map_embed + e.fp_embed + e.probe_width() + 4 + 4 * e.fourier + 4 + 3
        self.trunk = nn.Sequential(mlp([n_in] + [cfg.hidden] * cfg.layers), nn.GELU())
        self.heads = ParallelHeads(cfg.hidden, cfg.head_hidden, cfg.horizon, cfg.speed_input, cfg.speed_potentials)
        if cfg.speed_input:
            # Rows: (v - v_ref), then the speed offsets at SPEED_STEPS; zero: the old model.
            self.speed_w = nn.Parameter(torch.zeros(1 + len(SPEED_STEPS), cfg.hidden))
        # The trunk's leaf modules, flattened once (every query splits off the first); a
        # tuple, so they are not registered twice (the state_dict keeps its keys).
        mods = flat_modules(self.trunk)
        self._trunk_split = (mods[0], mods[1:])
        self._times = [cfg.dt * (k + 1) for k in range(cfg.horizon)]

    def _first_layer(self, enc, obstacle):
        """The trunk's first layer split at the context (:func:`context_split`): the term of
        the embeddings and the obstacle state (B, 1, hidden), the weight of the pose-dependent
        inputs (F, hidden), and the trunk's remaining modules."""
        ctx = torch.cat([enc["g"], enc["fp"], obstacle_features(obstacle[:, :3], self.window)], -1)  # (B, E+F+4)
        first, rest = self._trunk_split
        term, w = context_split(first, ctx)
        if self.cfg.speed_input:
            dv = obstacle_speed(obstacle, self.cfg.speed_ref) - self.cfg.speed_ref  # (B, 1)
            term = term + (dv @ self.speed_w[:1]).unsqueeze(1)
        return term, w, rest

    def _trunk_speed(self, off):
        """The trunk's pre-activation term of the speed offsets (B, Q, T=H) at SPEED_STEPS."""
        return off[..., [k - 1 for k in SPEED_STEPS]] @ self.speed_w[1:]

    def _pose_inputs(self, enc, poses, obstacle):
        """(B, Q, F) inputs that depend on the pose: probes, pose features, relative position."""
        return torch.cat([self.probe(enc, poses), pose_features(poses, self.window, self.cfg.encoder.fourier),
                          relative_features(poses, obstacle)], -1)

    def _trunk(self, enc, poses, obstacle):
        """The shared trunk: (B, Q, hidden) features and the speed offsets (B, Q, H) or None."""
        term, w, rest = self._first_layer(enc, obstacle)
        h = term + self._pose_inputs(enc, poses, obstacle) @ w  # (B, Q, hidden)
        off = None
        if self.cfg.speed_input:
            off = speed_offsets(poses, obstacle, self._times, self.cfg.speed_ref)[0]  # (B, Q, H)
            h = h + self._trunk_speed(off)
        for m in rest:
            h = m(h)
        return h, off

    def _trunk_dual(self, enc, poses, obstacle):
        """:meth:`_trunk` as duals: (B, Q, hidden), (B, Q, 3, hidden), offsets dual or None."""
        term, w, rest = self._first_layer(enc, obstacle)
        v, t = cat_duals([
            probe_features_dual(enc, poses, self.probe_mat, self.window),
            pose_features_dual(poses, self.window, self.cfg.encoder.fourier),
            relative_features_dual(poses, obstacle),
        ])  # (B, Q, F), (B, Q, 3, F)
        v, t = term + v @ w, t @ w
        off = None
        if self.cfg.speed_input:
            off = speed_offsets_dual(poses, obstacle, self._times, self.cfg.speed_ref)  # (B, Q, H), (B, Q, 3, H)
            v, t = v + self._trunk_speed(off[0]), t + self._trunk_speed(off[1])
        v, t = sequential_dual(rest, v, t)
        return v, t, off

    def _potential_args(self, poses, obstacle, stage):
        c = self.cfg
        times = self._times
        if stage:  # pose k at step k only: times (H, 1, 1) broadcast against the poses, one step each
            times = poses.new_tensor(times)[:, None, None]
        return poses, obstacle, self.probe_mat, times, c.speed_ref, c.walker, c.encoder.resolution, self.window

    def _potentials(self, poses, obstacle, stage=False):
        """The walker's potential offsets (B, Q, H, 2) (:func:`speed_potentials`), with
        ``stage`` those of pose k at step k (B, H, 2); or None."""
        if not self.cfg.speed_potentials:
            return None
        pot = speed_potentials(*self._potential_args(poses, obstacle, stage))[0]
        return pot[:, :, 0] if stage else pot

    def _potentials_dual(self, poses, obstacle, stage=False):
        """:meth:`_potentials` as a dual: (B, Q, H, 2), (B, Q, 3, H, 2) [stage: (B, H, 2),
        (B, H, 3, 2)], or None."""
        if not self.cfg.speed_potentials:
            return None
        val, tan = speed_potentials_dual(*self._potential_args(poses, obstacle, stage))
        return (val[:, :, 0], tan[:, :, :, 0]) if stage else (val, tan)

    def query(self, enc, poses, obstacle):
        """poses (B, Q, 3), obstacle (B, 3|4) state at k = 0 (x, y, heading[, speed]) ->
        (B, Q, H) potentials."""
        h, off = self._trunk(enc, poses, obstacle)
        return torch.sigmoid(self.heads(h, off, self._potentials(poses, obstacle)))  # (B, Q, H)

    def query_jacobian(self, enc, poses, obstacle):
        """:meth:`query` and its exact Jacobian by forward mode: (B, Q, H), (B, Q, H, 3)."""
        v, t, off = self._trunk_dual(enc, poses, obstacle)
        return sigmoid_dual(*self.heads.dual(v, t, extra=off, pot=self._potentials_dual(poses, obstacle)))

    def query_stage(self, enc, poses, obstacle):
        """poses (B, H, 3), pose k at step k -> (B, H): the diagonal of :meth:`query`."""
        h, off = self._trunk(enc, poses, obstacle)
        return torch.sigmoid(self.heads.diagonal(h, None if off is None else torch.diagonal(off, dim1=1, dim2=2),
                                                 self._potentials(poses, obstacle, stage=True)))

    def query_stage_jacobian(self, enc, poses, obstacle):
        """:meth:`query_stage` and its Jacobian: (B, H), (B, H, 3)."""
        v, t, off = self._trunk_dual(enc, poses, obstacle)
        if off is not None:  # step k's offset of pose k: (B, H) and its tangent (B, H, 3)
            off = (torch.diagonal(off[0], dim1=1, dim2=2), torch.diagonal(off[1], dim1=1, dim2=3).transpose(1, 2))
        pot = self._potentials_dual(poses, obstacle, stage=True)  # step k's of pose k: (B, H, 2), (B, H, 3, 2)
        y, ty = self.heads.diagonal_dual(v, t, extra=off, pot=pot)  # (B, H), (B, H, 3) logits
        y, jac = sigmoid_dual(y[..., None], ty[..., None])  # as one output per row: (B, H, 1), (B, H, 1, 3)
        return y[..., 0], jac[..., 0, :]


def relative_features(poses, obstacle):
    """Robot position relative to the obstacle, in the obstacle's heading frame [m]: (B, Q, 3)."""
    d = poses[..., :2] - obstacle[:, None, :2]
    c, s = torch.cos(obstacle[:, None, 2:3]), torch.sin(obstacle[:, None, 2:3])
    along = c * d[..., 0:1] + s * d[..., 1:2]
    across = -s * d[..., 0:1] + c * d[..., 1:2]
    return torch.cat([along, across, torch.sqrt((d ** 2).sum(-1, keepdim=True) + 1e-6)], -1)


def relative_features_dual(poses, obstacle):
    """:func:`relative_features` as a dual: (B, Q, 3), (B, Q, 3, 3)."""
    v = relative_features(poses, obstacle)
    d = poses[..., :2] - obstacle[:, None, :2]  # (B, Q, 2)
    c, s = torch.cos(obstacle[:, None, 2:3]), torch.sin(obstacle[:, None, 2:3])  # (B, 1, 1)
    c, s = c.expand_as(d[..., :1]), s.expand_as(d[..., :1])
    r = v[..., 2:3]
    zero = torch.zeros_like(r)
    gx = torch.cat([c, -s, d[..., 0:1] / r], -1)  # d/dx of (along, across, distance)
    gy = torch.cat([s, c, d[..., 1:2] / r], -1)
    return v, torch.stack([gx, gy, torch.cat([zero, zero, zero], -1)], 2)

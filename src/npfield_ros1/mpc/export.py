"""Export of NPField-DynamicMLP into a CasADi function, for MPCs that want the network
inside their own expression graph (compiled, no PyTorch call per iteration).

The graph is built once per model with the per-re-plan quantities as inputs:

    J(pose (3,), ctx (hidden,), fmap (C*s*s,), sdf (S*S,), obstacle (3,) or (4,)) -> (H,) potentials

(the obstacle is (x, y, heading, speed) for a model with the speed input, else (x, y, heading))

``ctx`` is the constant part of the trunk's first layer (W_ctx @ [g, fp, obs] + b), computed
once per re-plan by :func:`replan_inputs`; ``fmap`` the attended map features and ``sdf`` the
encoder's distance channel (zeros for a model without one), both read at every footprint
probe by parametric bilinear interpolants that reproduce ``grid_sample``
(align_corners=False, border padding) exactly. GELU is the exact erf form, as in PyTorch.
"""

import math

import casadi as ca
import numpy as np
import torch

from npfield_ros1.models.dynamic_mlp import SPEED_STEPS, DynamicMLP
from npfield_ros1.models.features import ABSENT_J, obstacle_features, obstacle_speed
from npfield_ros1.mpc.errors import MPCError


def _gelu(x):
    return 0.5 * x * (1 + ca.erf(x / math.sqrt(2.0)))


def _dm(t: torch.Tensor) -> ca.DM:
    return ca.DM(t.detach().cpu().double().numpy())


def export_dynamic_mlp(model: DynamicMLP) -> ca.Function:
    if not isinstance(model, DynamicMLP):
        raise MPCError("export is implemented for NPField-DynamicMLP only")
    e = model.cfg.encoder
    window = e.submap_size * e.resolution
    s = (e.submap_size + 3) // 4  # the feature map's side
    c_n, hidden = e.channels, model.cfg.hidden
    side = e.submap_size
    pose, ctx = ca.MX.sym("pose", 3), ca.MX.sym("ctx", hidden)
    speed = model.cfg.speed_input
    fmap, obs = ca.MX.sym("fmap", c_n * s * s), ca.MX.sym("obstacle", 4 if speed else 3)
    sdf = ca.MX.sym("sdf", side * side)
    x, y, th = pose[0], pose[1], pose[2]
    axis, axis_full = np.arange(s, dtype=float), np.arange(side, dtype=float)
    lut = ca.interpolant("fmap_lut", "linear", [axis, axis], c_n)
    lut_sdf = ca.interpolant("sdf_lut", "linear", [axis_full, axis_full], 1)

    def pixel(v, n):  # grid_sample(align_corners=False, padding=border): index = v / W * n - 0.5, clamped
        return ca.fmin(ca.fmax(v / window * n - 0.5, 0), n - 1)

    probes, points = [], []
    for ox, oy in model.probes.double().numpy():
        px = x + ca.cos(th) * ox - ca.sin(th) * oy
        py = y + ca.sin(th) * ox + ca.cos(th) * oy
        points.append((px, py))
        probes.append(lut(ca.vertcat(pixel(px, s), pixel(py, s)), fmap))  # (C,)
        if e.sdf_input:
            probes.append(lut_sdf(ca.vertcat(pixel(px, side), pixel(py, side)), sdf))  # (1,)
    xn, yn = x * (2.0 / window) - 1.0, y * (2.0 / window) - 1.0
    feats = [xn, yn, ca.sin(th), ca.cos(th)]
    for k in range(e.fourier):
        a = math.pi * 2 ** k
        feats += [ca.sin(xn * a), ca.sin(yn * a), ca.cos(xn * a), ca.cos(yn * a)]
    dx, dy = x - obs[0], y - obs[1]
    co, so = ca.cos(obs[2]), ca.sin(obs[2])
    rel = [co * dx + so * dy, -so * dx + co * dy, ca.sqrt(dx ** 2 + dy ** 2 + 1e-6)]
    var_in = ca.vertcat(*probes, *feats, *rel)
    lin0 = model.trunk[0][0]
    n_ctx = e.map_embed + e.fp_embed + 4
    pre = ctx + ca.mtimes(_dm(lin0.weight[:, n_ctx:]), var_in)
    off = []
    if speed:  # speed offsets r(v t) - r(v_ref t) of steps 1..H (features.speed_offsets)
        v_ref = model.cfg.speed_ref
        for k in range(model.cfg.horizon):
            t = model.cfg.dt * (k + 1)
            r_v = ca.sqrt((dx - obs[3] * t * co) ** 2 + (dy - obs[3] * t * so) ** 2 + 1e-6)
            r_ref = ca.sqrt((dx - v_ref * t * co) ** 2 + (dy - v_ref * t * so) ** 2 + 1e-6)
            off.append(r_v - r_ref)
        pre = pre + ca.mtimes(_dm(model.speed_w[1:].T), ca.vertcat(*[off[k - 1] for k in SPEED_STEPS]))
    h = _gelu(pre)
    layers = [m for m in model.trunk[0] if isinstance(m, torch.nn.Linear)][1:]
    for lin in layers:
        h = _gelu(ca.mtimes(_dm(lin.weight), h) + _dm(lin.bias))
    heads = model.heads
    pots = _speed_potentials(model, points, obs) if model.cfg.speed_potentials else None
    outs = []
    for k in range(model.cfg.horizon):
        zk = ca.mtimes(_dm(heads.w1[k].T), h) + _dm(heads.b1[k])
        if speed:
            zk = zk + off[k] * _dm(heads.w_speed[k])
        if pots is not None:
            zk = zk + ca.mtimes(_dm(heads.w_pot[k].T), pots[k])
        logit = ca.dot(_dm(heads.w2[k]), _gelu(zk)) + float(heads.b2[k])
        if pots is not None:
            logit = logit + ca.dot(_dm(heads.out_pot[k]), pots[k])
        outs.append(1.0 / (1.0 + ca.exp(-logit)))
    return ca.Function("npfield_dynamic_mlp", [pose, ctx, fmap, sdf, obs], [ca.vertcat(*outs)],
                       ["pose", "ctx", "fmap", "sdf", "obstacle"], ["J"])


def _speed_potentials(model: DynamicMLP, points, obs):
    """features.speed_potentials of steps 1..H for the probe positions ``points``: (2,) each."""
    c = model.cfg
    hx, hy = c.walker.half
    w1, w2 = c.walker.w
    tau = c.walker.soft_min
    window = c.encoder.submap_size * c.encoder.resolution
    co, so = ca.cos(obs[2]), ca.sin(obs[2])

    def potential(speed, t):  # J and logit(J) of the footprint's soft distance to the walker's box in the window
        travel = speed * t
        lo, hi = -hx, hx  # features.walker_distances: the centre line's interval in the window
        for centre, u in ((obs[0] + travel * co, co), (obs[1] + travel * so, so)):
            u = ca.if_else(ca.fabs(u) < 1e-6, 1e-6, u)
            a, b = -centre / u, (window - centre) / u
            lo, hi = ca.fmax(lo, ca.fmin(a, b)), ca.fmin(hi, ca.fmax(a, b))
        mid, half = 0.5 * (lo + hi), ca.fmax(0.5 * (hi - lo), 0)
        dists = []
        for px, py in points:
            along = co * (px - obs[0]) + so * (py - obs[1]) - travel - mid
            across = -so * (px - obs[0]) + co * (py - obs[1])
            ex, ey = ca.fabs(along) - half, ca.fabs(across) - hy
            outside = ca.sqrt(ca.fmax(ex, 0) ** 2 + ca.fmax(ey, 0) ** 2 + 1e-8)
            dists.append(outside + ca.fmin(ca.fmax(ex, ey), 0))
        d = -tau * ca.logsumexp(ca.vertcat(*dists) / -tau)
        j = ca.if_else(hi > lo, w1 * (0.5 * math.pi + ca.atan(w2 - w2 * d / c.encoder.resolution)), 0)
        jl = ca.fmax(j, ABSENT_J)
        return ca.vertcat(j, ca.log(jl) - ca.log1p(-jl))

    return [potential(obs[3], c.dt * (k + 1)) - potential(c.speed_ref, c.dt * (k + 1)) for k in range(c.horizon)]


def replan_inputs(model: DynamicMLP, enc: dict, obstacle) -> tuple:
    """(ctx, fmap, sdf) numeric inputs of the exported function for one encoding and obstacle."""
    e = model.cfg.encoder
    window = e.submap_size * e.resolution
    ob = torch.as_tensor(np.asarray(obstacle, dtype=np.float32)).reshape(1, -1)
    with torch.no_grad():
        c = torch.cat([enc["g"], enc["fp"], obstacle_features(ob[:, :3], window)], -1)[0]  # (n_ctx,)
        lin0 = model.trunk[0][0]
        ctx = lin0.weight[:, : c.shape[0]] @ c + lin0.bias
        if model.cfg.speed_input:  # the trunk's (v - v_ref) row, as in DynamicMLP._first_layer
            ctx = ctx + (obstacle_speed(ob, model.cfg.speed_ref)[0, 0] - model.cfg.speed_ref) * model.speed_w[0]
        fmap = enc["fmap"][0].permute(1, 2, 0).reshape(-1)  # (s_y, s_x, C) flattened: C fastest
        side = e.submap_size
        sdf = enc["sdf"][0, 0].reshape(-1) if "sdf" in enc else torch.zeros(side * side)  # (S_y, S_x) flattened
    return ctx.double().numpy(), fmap.double().numpy(), sdf.double().numpy()

# Training recipe (npfield train --variant V --data DIR --out FILE [--config config/train.yaml]).
# `common` applies to every variant; a variant's own section overrides it; `model` holds
# architecture overrides (see the *Config dataclasses in src/npfield_ros1/models/).
common:
  steps: 3000
  batch_frames: 32          # frames per step: each frame runs the (costlier) map encoder once
  queries_per_frame: 256    # queries per frame share that encoding
  lr: 0.002
  weight_decay: 0.0001
  warmup: 100
  grad_clip: 1.0
  lambda_map: 1.0           # auxiliary occupancy loss weight
  alpha: 2.0                # w(d) = 1 + alpha exp(-(d/sigma)^2 / 2)
  sigma: 0.5                # m
  near_dynamic: 0.0         # share of a frame's queries redrawn within 1.25 m of the walker's track
  val_every: 250
  val_frames: 64
  seed: 0
  amp: false                # bf16 autocast, only on a CUDA device
  threads: 1                # `make train` runs two variants side by side, one core each
# How the shipped weights were obtained (`make train` runs only step 1, from scratch, on the
# dataset of config/dataset.yaml as it is now, i.e. with walker speeds; it does NOT reproduce
# them; each checkpoint's `history` records the runs that wrote it, from the speed stage on):
# 1. On the seed-0 paper-scale dataset without speeds (every walker at 0.3 m/s; dataset.yaml
#    without obstacle_speeds): these `steps`, one thread each, DynamicMLP and GPT side by
#    side, then StaticMLP. DynamicMLP and GPT were started with 6000 and switched to 10000
#    at steps 1250 and 2000 (resume with --steps: the cosine re-spans the new count; early in
#    the schedule the LR barely changes). About 65 min (DynamicMLP), 21 min (StaticMLP) and
#    95 min (GPT) of one core each (StaticMLP at hidden 128: 16 min). The GPT was then
#    resumed on two threads with --steps 14000, again to 27000 (warm restarts, ~75 min), to
#    43000 (~100 min) and to 60000 with near_dynamic: 0.5 (~115 min; uniform queries before).
#    StaticMLP ships as it came out of this step.
# 2. The speed stage (`stages: speed` below; `make finetune-speed INIT=DIR` with DIR holding
#    the step-1 dynamic_mlp.pt and gpt.pt) for DynamicMLP and GPT on the seed-0 dataset with
#    speeds (config/dataset.yaml), one thread each, side by side, on the shared 2-core
#    machine shared with four other jobs. DynamicMLP: 2800 steps planned, stopped at 250 and
#    resumed with --steps 2000 (~50 min); GPT: 1600 planned, resumed at 250 with --steps 1000
#    and at 750 (~75 min). The GPT of this stage was not shipped (worse at 0.3 m/s; README,
#    accuracy). models/<variant>.pt are step 1's.
# 3. DynamicMLP only, continued from step 2 (--init the step-2 file): `stages: speed` again
#    with --steps 3000 (~60 min, one thread, niced beside benchmarks), then
#    `stages: speed_unfrozen` from that (run from a copy of this file with these values under
#    `speed`), planned 3000, resumed at 750 with --steps 1500 and
#    stopped at 1250 for the session's end; then `--stage speed_unfrozen --init` that file
#    with --steps 2000 (~22 min, one thread, niced), then again from that file with
#    --steps 4000 (~45 min, niced beside benchmarks).
# 4. DynamicMLP, the walker potential offsets grown onto step 3's file (--init it; the new
#    weights start at zero): `stages: speed` with --steps 4000 (~20 min, one thread, the
#    other core training the GPT), then `--stage speed_unfrozen --init` that file with
#    --steps 3000 (~20 min). This ships as models/dynamic_mlp_speed.pt.
#    GPT: `--stage speed --init models/gpt.pt` (step 1's GPT: the speed inputs and the
#    potential offsets both start at zero), planned 1500, resumed with --steps 4000 and
#    with --steps 7000 (~60 min, one thread, beside the DynamicMLP and benchmarks). This
#    ships as models/gpt_speed.pt.
static_mlp:
  steps: 4000
dynamic_mlp:
  steps: 10000
  stages:
    speed:                  # the speed input grown onto the pre-speed weights (see the top)
      init: ""              # required: --init PRE_SPEED.pt (make finetune-speed INIT=DIR)
      steps: 2000
      lr: 0.0005
      warmup: 50
      lambda_map: 0.0       # the encoders are fixed: nothing for the occupancy decoder to shape
      freeze: [map_enc, fp_enc, decoder]
      near_dynamic: 0.25    # the speed matters only near the walker's track
      boosted: [heads.w_pot, heads.out_pot]  # the walker's potential offsets start at zero: 10 x lr
    speed_unfrozen:         # after `speed`: every weight free, so the encoders can carry the speed too
      init: ""              # required: --init the `speed` stage's checkpoint
      steps: 3000
      lr: 0.0003
      warmup: 50
      lambda_map: 1.0       # the encoders move again: keep the occupancy decoder's loss
      near_dynamic: 0.25
      boosted: [heads.w_pot, heads.out_pot]
gpt:
  steps: 10000              # a GPT step costs ~2x an MLP step on the CPU
  queries_per_frame: 32     # 21 tokens per query: keep a step at about 1000 queries on a CPU
  lr: 0.001
  near_dynamic: 0.5         # 32 uniform queries put ~1 in 9 samples near the walker, where the horizon matters
  stages:
    speed:
      init: ""
      steps: 1500           # a GPT step costs ~2x a DynamicMLP step
      lr: 0.0001            # 0.0003 moved the pre-speed weights enough to lose accuracy at 0.3 m/s
      warmup: 50
      lambda_map: 0.0
      freeze: [map_enc, fp_enc, decoder]
      boosted: [fusion_speed, query_pot, out_pot]  # the speed inputs start at zero: 10 x lr

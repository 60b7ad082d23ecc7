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
  val_every: 250
  val_frames: 64
  seed: 0
  amp: false                # bf16 autocast, only on a CUDA device
  threads: 1                # `make train` runs two variants side by side, one core each
# The shipped weights: each variant trained with `steps` below, the MLPs at 3000 and the GPT
# at 2000 first, then resumed with --steps to these counts (the cosine schedule re-spans the
# new count from where it stood: a warm restart). About 1.2 h (DynamicMLP), 0.5 h
# (StaticMLP) and 1.3 h (GPT; the last 4000 steps on two threads) of CPU each.
static_mlp:
  steps: 4000
dynamic_mlp:
  steps: 10000
gpt:
  steps: 10000              # a GPT step costs ~2x an MLP step on the CPU
  queries_per_frame: 32     # 21 tokens per query: keep a step at about 1000 queries on a CPU
  lr: 0.001

# The paper's NPField-GPT (4 layers, 4 heads, width 576): the configuration for a GPU.
# npfield train --variant gpt --config config/models/gpt_paper.yaml --data DIR --out FILE --device cuda
common:
  steps: 20000
  batch_frames: 64
  queries_per_frame: 64
  lr: 0.0003
  warmup: 500
  val_every: 1000
  amp: true
gpt:
  model: {d_model: 576, n_layer: 4, n_head: 4}

# The representation experiments (motionte_ros/representation/), one section each.
#   motionte represent <experiment> --config config/represent.yaml --checkpoint ... [--json P]
# `data:` takes DataConfig fields (motionte_ros/data/dataset.py); {} is the
# default CMU dataset (60 Hz, 100 -> 100 frames, subject-disjoint splits).

classify:                       # Table 1: motionte represent classify --out DIR
  data: {}
  include_expmap: true          # the CMU exp-map benchmark's 8 actions join the CMU trials
  heldout_fraction: 0.25        # recordings of each action held out (those unseen by the encoders first)
  test_seconds: 8.0             # the first 8 s of each held-out recording are tested
  min_history_frames: 30        # earlier frames of a window repeat the first frame
  train_stride_frames: 5
  test_stride_frames: 2
  max_train_steps_per_class: 1500
  layers: [lower, bottleneck, upper]
  raw_window: true              # the 100-frame input window itself (7200 numbers)
  dsae: true                    # deep sparse autoencoder of 0.2 s, as many parameters as the first encoder
  dsae_config: {clip_frames: 12, code_units: 100, epochs: 8}
  dsae_max_clips: 20000
  hidden_units: [50, 20]        # N-50-20-M
  epochs: 40
  lr: 0.003
  seed: 0
  num_threads: 2

limbs:                          # Table 3: motionte represent limbs --checkpoint S.pt C.pt H.pt
  data: {}
  split: test
  limbs: [trunk, left_arm, right_arm, left_leg, right_leg]
  windows_per_action: 500
  seed: 0
  num_threads: 2

pictures:                       # Figures 1, 3, 4: motionte represent pictures --out DIR
  data: {}
  sta_windows: 4000
  sta_units: 6
  sta_threshold: 0.8            # scaled unit activity above which a window is averaged
  sta_percentile: 1.0
  latent_actions: [walking, running, jumping, dancing, cartwheel, basketball, soccer, washwindow]
  latent_stride_frames: 6       # 10 Hz latent steps
  latent_max_seconds: 20.0
  gpfa_iterations: 100
  forecast_windows_per_action: 1
  seed: 0
  num_threads: 2

finetune:                       # H-TE-F: motionte represent finetune --output models/h_te_f_walking.pt
  data: {}
  action: walking
  limb_dropout: 0.0
  train_stride_frames: 2
  epochs: 10
  max_train_windows: 6000
  batch_size: 200
  lr: 0.0005
  loss_norm: euclidean           # the shipped model's training loss
  time_budget_s: 180
  windows_per_action: 500
  seed: 0
  num_threads: 2

finetune_limb_dropout:          # --section finetune_limb_dropout: every action, one limb dropped half the time
  data: {}
  action: ''
  limb_dropout: 0.5
  train_stride_frames: 2
  epochs: 10
  max_train_windows: 6000
  batch_size: 200
  lr: 0.0005
  loss_norm: euclidean           # the shipped model's training loss
  time_budget_s: 180
  windows_per_action: 500
  seed: 0
  num_threads: 2

calibrate:                      # MC-dropout coverage: motionte represent calibrate --output C.pt
  data: {stride_frames: 2}      # val (subject 35) has 34 windows at the default stride 10
  fit_sources: [val, expmap]    # pooled fit: the val split and the usable exp-map files
  spread_model: roughness       # sigma also scales with the observed motion's roughness
  multipliers: out_of_group     # k_p,t: quantiles of each action group under the fit on the others
  test_split: test
  num_samples: [8, 32]
  windows_per_action: 200
  seed: 0
  batch_size: 50
  num_threads: 1

finetune_all:                   # --section finetune_all: the control for limb dropout (same training, none dropped)
  data: {}
  action: ''
  limb_dropout: 0.0
  train_stride_frames: 2
  epochs: 10
  max_train_windows: 6000
  batch_size: 200
  lr: 0.0005
  loss_norm: euclidean           # the shipped model's training loss
  time_budget_s: 180
  windows_per_action: 500
  seed: 0
  num_threads: 2

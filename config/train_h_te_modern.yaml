# Train H-TE with the named 'modern' recipe (the shipped model, docs/models.md): Glorot init,
# tanh units, a gated residual to the last input frame plus a learnt, damped
# constant-velocity extrapolation, an encoder that sees the motion relative to that pose and
# the pose, a DCT output head (the 20 lowest temporal frequencies), Adam with cosine decay
# over batches of 100, a loss of joint distances with a velocity term, and yaw/mirror/speed
# augmentation; it observes the last 10 frames (0.17 s;
# the paper: 100).  Each lever was chosen on the validation split (docs/models.md).
#   motionte train --config config/train_h_te_modern.yaml --json out/train_h_te_modern.json
model: h_te
recipe: modern
model_config:
  input_frames: 10        # observed frames (the paper: 100); data.input_frames the same
  init: xavier            # Glorot-uniform initialisation
  residual: true          # predict offsets from the last observed pose
  residual_gate: true     # learn the weight of the last pose in each output number (from 1)
  output_dct_coefficients: 20  # predict the 20 lowest DCT coefficients of each coordinate
  relative_input: true    # the encoder sees the window minus its last pose ...
  relative_anchor: true   # ... and that pose itself in the last frame (docs/models.md)
  velocity_residual: true # + learnt gains x the last frame-to-frame motion, damped (10 frames)
  input_scale: 10.0       # decimetres inside the network
  activation: tanh        # zero-centred hidden units (sigmoid: the paper)
data:
  fps: 60.0
  input_frames: 10
  output_frames: 100
  stride_frames: 2        # five times as many training windows as the default 10
epochs: 20               # the validation split (01, 35) is best by epoch 6-17 (docs/models.md)
batch_size: 100          # the paper: 300-500; 4x the steps per epoch
optimizer: adam
lr: 0.001
lr_final_fraction: 0.05
weight_decay: 0.0001
augment_yaw: true       # random rotation about Z (the data keeps global rotation)
augment_mirror: true    # left <-> right mirrored windows
augment_speed_min: 0.33 # each window time-warped to a speed in 0.33-1.5x (slow motion)
augment_speed_max: 1.5
input_dropout_start: 0.1
input_dropout_end: 0.3
velocity_loss_weight: 1.0
loss_norm: euclidean     # each joint's distance (the MPJPE the benchmarks score), not squared
max_val_windows: 2000
classifier_epochs: 30
time_budget_s: 0         # none: a stop that depends on the host's load would change the weights
seed: 0
num_threads: 1           # one thread: as fast on the shared 2-core host, and reproducible
output: out/h_te_cmu_modern.pt

# Train the siMLPe-style MLP baseline (Guo et al. 2023) on the CMU data at 60 Hz,
# the same windows, split and trainer as the temporal encoders (motionte_ros/models/simlpe.py).
#   motionte train --config config/train_simlpe.yaml --json out/train_simlpe.json
# Sized for the shared 2-core CPU: 8 blocks (the paper: 48).  All 8792 training windows
# for 25 epochs, the temporal encoders' epoch count (about 4 minutes).
model: simlpe
recipe: modern
model_config:
  blocks: 8
data:
  fps: 60.0
  input_frames: 100
  output_frames: 100
  stride_frames: 2        # the temporal encoders' windows
epochs: 25
batch_size: 128
optimizer: adam
lr: 0.001                 # siMLPe: Adam 3e-4 over far more steps
lr_final_fraction: 0.1
weight_decay: 0.0001
input_dropout_start: 0.0  # siMLPe uses no input dropout
input_dropout_end: 0.0
velocity_loss_weight: 1.0 # siMLPe's velocity term
loss_reduction: mean
loss_norm: euclidean      # siMLPe's loss: the mean joint distance (and of velocities)
max_val_windows: 144      # the whole validation split
time_budget_s: 900         # safety stop on a busy machine (after the epoch that passes it)
classifier_epochs: 0      # a baseline: no action classifier
seed: 0
num_threads: 2
output: out/models/simlpe_cmu.pt  # out/ is git-ignored: not shipped

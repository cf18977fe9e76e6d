# Train the residual GRU seq2seq baseline (Martinez et al. 2017) on the CMU data at 60 Hz,
# the same windows, split and trainer as the temporal encoders (motionte_ros/models/gru.py).
#   motionte train --config config/train_gru.yaml --json out/train_gru.json
# Sized for the shared 2-core CPU: a 256-unit cell (the paper: 1024) stepping every
# 3rd frame (20 Hz; the paper runs at 25 Hz).  All 8792 training windows for 25 epochs,
# the temporal encoders' epoch count (about 4 minutes with denormals flushed to zero).
model: gru
recipe: modern
model_config:
  hidden_units: 256
  tied: true              # one cell for encoder and decoder, as in the paper
  frame_step: 3
data:
  fps: 60.0
  input_frames: 100
  output_frames: 100
  stride_frames: 2        # the temporal encoders' windows
epochs: 25
batch_size: 64
optimizer: adam
lr: 0.001
lr_final_fraction: 0.1
weight_decay: 0.0
input_dropout_start: 0.0  # the paper's GRU uses no input dropout
input_dropout_end: 0.0
velocity_loss_weight: 0.0
loss_reduction: mean
max_train_windows: 0       # all
max_val_windows: 144      # the whole validation split
time_budget_s: 900         # safety stop on a busy machine (after the epoch that passes it)
classifier_epochs: 0      # a baseline: no action classifier
seed: 0
num_threads: 2
output: out/models/gru_cmu.pt  # out/ is git-ignored: not shipped

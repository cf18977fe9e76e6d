# Train S-TE with the paper's recipe (Bütepage et al. 2017) on the CMU data at 60 Hz.
#   motionte train --config config/train_s_te.yaml --json out/train_s_te.json
model: s_te
recipe: paper
model_config:
  init: sparse_gaussian   # sparse Gaussian initialisation (Martens 2010)
  residual: false         # predict absolute poses, as in the paper
data:
  fps: 60.0
  input_frames: 100
  output_frames: 100
  stride_frames: 5        # twice as many training windows as the default 10
epochs: 25
batch_size: 400
optimizer: sgd
lr: 0.01
momentum: 0.9
weight_decay: 0.0005
input_dropout_start: 0.1
input_dropout_end: 0.3
velocity_loss_weight: 0.0
max_val_windows: 2000
classifier_epochs: 30
time_budget_s: 400       # safety stop on a busy machine (after the epoch that passes it)
seed: 0
num_threads: 2
output: out/s_te_cmu_paper.pt

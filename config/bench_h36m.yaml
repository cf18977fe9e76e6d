# Human3.6M (motionte_ros/benchmarks/h36m.py).  No H3.6M data ships (its licence);
# point --data at the exp-map release (h3.6m/dataset with S1/ ... S11/):
#   motionte benchmark h36m --config config/bench_h36m.yaml --data PATH \
#     --cross-checkpoint models/h_te_cmu.pt --json out/bench_h36m.json \
#     --png out/bench_h36m.png
# Protocol: train S1 S6 S7 S8 S9 S11, test S5, 256 seeded windows per action (128 per
# sub-action), all 32 joints scored, frames 2 4 8 10 14 25 at 25 Hz.
data: ''
train_subjects: [S1, S6, S7, S8, S9, S11]
test_subject: S5
input_frames: 50              # observed window (MSR-GCN observes the last 10, siMLPe 50)
output_frames: 25
windows_per_subaction: 128
train_stride_frames: 10       # the reference uses every window (1); 10 keeps CPU memory and time low
save_dir: out/bench_h36m_models
models:
  - model: zero_velocity
  - model: constant_velocity
  - label: gru
    model: gru
    model_config: {hidden_units: 256, tied: true}
    train: {epochs: 20, batch_size: 128, optimizer: adam, lr: 0.001, lr_final_fraction: 0.1,
            weight_decay: 0.0, input_dropout_start: 0.0, input_dropout_end: 0.0,
            loss_reduction: mean, time_budget_s: 600, seed: 0, num_threads: 2}
  - label: simlpe
    model: simlpe
    model_config: {blocks: 8}
    train: {epochs: 20, batch_size: 128, optimizer: adam, lr: 0.001, lr_final_fraction: 0.1,
            weight_decay: 0.0001, input_dropout_start: 0.0, input_dropout_end: 0.0,
            velocity_loss_weight: 1.0, loss_reduction: mean, loss_norm: euclidean,
            time_budget_s: 600, seed: 0, num_threads: 2}
  # The H-TE recipe chosen on the CMU benchmark's validation split (config/bench_cmu.yaml,
  # docs/benchmarks.md), observing the 10 frames MSR-GCN observes; not tuned on H3.6M.
  - label: h_te_anchor_in10
    model: h_te
    input_frames: 10
    model_config: {residual: true, residual_gate: true, relative_input: true,
                   relative_anchor: true, anchor_scale: 1.0,
                   joint_units: 40, limb_units: 120, node_units: 200, body_units: 600,
                   upper_units: 600, init: xavier, activation: tanh, input_scale: 10.0}
    train: {epochs: 20, batch_size: 128, optimizer: adam, lr: 0.001, lr_final_fraction: 0.05,
            weight_decay: 0.0, input_dropout_start: 0.0, input_dropout_end: 0.0,
            velocity_loss_weight: 1.0, loss_reduction: mean, loss_norm: euclidean,
            time_budget_s: 600, seed: 0, num_threads: 2}
# Cross-dataset test (the paper's): CMU-trained standard-body checkpoints on all subjects.
cross_checkpoints: []
cross_subjects: [S1, S5, S6, S7, S8, S9, S11]
cross_windows_per_action: 256
cross_stride_frames: 10
seed: 0

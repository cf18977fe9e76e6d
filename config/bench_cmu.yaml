# The CMU 8-action exp-map benchmark (motionte_ros/benchmarks/cmu_benchmark.py):
#   motionte benchmark cmu --config config/bench_cmu.yaml \
#     --json out/bench_cmu.json --png out/bench_cmu.png
# Test windows and scoring are LTD's / MSR-GCN's (8 seeded windows per test file,
# all 38 joints, frames 2 4 8 10 14 25 at the nominal 25 Hz).  The scored frames are
# the 25 after frame idx + 50 whatever a model observes: MSR-GCN observes the last
# 10 frames, the baselines here the last 50, the encoders 10 (input_frames per model).
# Each model trains on every window of its own length (observed + 25 frames).
# Choose recipes on held-out train files, not the test split: add --validate.
# Every model trains all its epochs (time_budget_s, 900 s each, is only a safety stop, so
# the table does not depend on the host's speed; the baselines had 180 s until 2026-12-18,
# which cut them at 12-22 of 30 epochs; the encoders need 0.5-1.5 minutes here).
data_root: ''                 # $MOTIONTE_DATA or ../shared/data
input_frames: 50              # observed window cut for every test window
output_frames: 25
test_windows_per_file: 8
train_stride_frames: 1        # every training window, as the reference loaders
save_dir: out/bench_cmu_models
models:
  - model: zero_velocity
  - model: constant_velocity
  - label: gru
    model: gru
    model_config: {hidden_units: 256, tied: true}
    train: {epochs: 30, batch_size: 128, optimizer: adam, lr: 0.001, lr_final_fraction: 0.1,
            weight_decay: 0.0, input_dropout_start: 0.0, input_dropout_end: 0.0,
            loss_reduction: mean, time_budget_s: 900, seed: 0, num_threads: 2}
  - label: simlpe
    model: simlpe
    model_config: {blocks: 8}
    train: {epochs: 30, batch_size: 128, optimizer: adam, lr: 0.001, lr_final_fraction: 0.1,
            weight_decay: 0.0001, input_dropout_start: 0.0, input_dropout_end: 0.0,
            velocity_loss_weight: 1.0, loss_reduction: mean, loss_norm: euclidean,
            time_budget_s: 900, seed: 0, num_threads: 2}
  # The package's H-TE with the gated residual and the DCT output head (the 10 lowest of 25
  # frequencies), observing the 10 frames MSR-GCN observes; squared-error loss (the best
  # encoder until 2026-12-15 evening).
  - label: h_te_dct_in10
    model: h_te
    input_frames: 10
    model_config: {residual: true, residual_gate: true, output_dct_coefficients: 10,
                   init: xavier, activation: tanh, input_scale: 10.0}
    train: {epochs: 30, batch_size: 128, optimizer: adam, lr: 0.001, lr_final_fraction: 0.05,
            weight_decay: 0.0, input_dropout_start: 0.0, input_dropout_end: 0.0,
            velocity_loss_weight: 1.0, loss_reduction: mean, time_budget_s: 900, seed: 0,
            num_threads: 2}
  # Chosen on the validation split (--validate; docs/benchmarks.md): the encoder sees the
  # window relative to its last pose, layers twice the default widths, per-frame outputs,
  # and the loss is each joint's distance (the scored error) instead of its square
  # (the best encoder until 2026-12-18).
  - label: h_te_rel_in10
    model: h_te
    input_frames: 10
    model_config: {residual: true, residual_gate: true, relative_input: true,
                   joint_units: 40, limb_units: 120, node_units: 200, body_units: 600,
                   upper_units: 600, init: xavier, activation: tanh, input_scale: 10.0}
    train: {epochs: 30, batch_size: 128, optimizer: adam, lr: 0.001, lr_final_fraction: 0.05,
            weight_decay: 0.0, input_dropout_start: 0.0, input_dropout_end: 0.0,
            velocity_loss_weight: 1.0, loss_reduction: mean, loss_norm: euclidean,
            time_budget_s: 900, seed: 0, num_threads: 2}
  # The same with the last pose itself in the relative window's last frame
  # (relative_anchor) at 1 network unit per metre (anchor_scale; the motion gets 10):
  # chosen on the validation split (docs/benchmarks.md, 2026-12-18).
  - label: h_te_anchor_in10
    model: h_te
    input_frames: 10
    model_config: {residual: true, residual_gate: true, relative_input: true,
                   relative_anchor: true, anchor_scale: 1.0,
                   joint_units: 40, limb_units: 120, node_units: 200, body_units: 600,
                   upper_units: 600, init: xavier, activation: tanh, input_scale: 10.0}
    train: {epochs: 30, batch_size: 128, optimizer: adam, lr: 0.001, lr_final_fraction: 0.05,
            weight_decay: 0.0, input_dropout_start: 0.0, input_dropout_end: 0.0,
            velocity_loss_weight: 1.0, loss_reduction: mean, loss_norm: euclidean,
            time_budget_s: 900, seed: 0, num_threads: 2}

# H-TE for camera body trackers, shipped as models/h_te_tracker.pt (the model the predictor
# loads for a camera tracker's joint_mapping, docs/models.md): the modern recipe
# (config/train_h_te_modern.yaml) on every CMU source here (AMC, BVH, the DAZ-layout BVH,
# the DeepMimic retargetings, the exp-map benchmark's train files that are no held-out
# subject's trial), validation subjects 01, 35 and 94, windows every 4 frames, and half of
# each batch degraded like a 30 Hz camera tracker (data/tracker_degradation.degrade_windows)
# with bone lengths scaled by up to 10 %: run A2 of docs/studies/tracker_retrain.md, the
# rule's pick on the degraded validation group.
#   motionte train --config config/train_h_te_tracker.yaml --json out/train_h_te_tracker.json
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
  stride_frames: 4        # 2.3 times the modern recipe's windows (the data grew 4.5 times)
  formats: [amc, bvh, bvh_daz, deepmimic, expmap]
  val_subjects: ['01', '35', '94']   # 94's Indian dance gives validation a dance class
epochs: 20
batch_size: 100          # the paper: 300-500; 4x the steps per epoch
optimizer: adam
lr: 0.001
lr_final_fraction: 0.05
weight_decay: 0.0001
augment_yaw: true       # random rotation about Z (the data keeps global rotation)
augment_mirror: true    # left <-> right mirrored windows
augment_speed_min: 0.33 # each window time-warped to a speed in 0.33-1.5x (slow motion)
augment_speed_max: 1.5
augment_tracker_fraction: 0.5  # half of each batch looks like a camera tracker's output:
augment_tracker:               # TrackerDegradation's defaults (30 Hz, jitter 2-16 mm, 5 %
  jitter_smoothing_s: 0.0      # lost joints, tilt up to 15 degrees) with white jitter: better
                               # on validation than the slow jitter the tracker set now has
augment_bone_scale: 0.1        # and its bones 0.9-1.1 times as long
input_dropout_start: 0.1
input_dropout_end: 0.3
velocity_loss_weight: 1.0
loss_norm: euclidean     # each joint's distance (the MPJPE the benchmarks score), not squared
max_val_windows: 2000
classifier_epochs: 30
time_budget_s: 0         # none: a stop that depends on the host's load would change the weights
seed: 0
num_threads: 1           # one thread: as fast on the shared 2-core host, and reproducible
output: out/h_te_tracker.pt

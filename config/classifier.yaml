# The published action classifier (motionte_ros/representation/action_classifier.py):
#   motionte classifier --checkpoint models/h_te_cmu.pt --config config/classifier.yaml \
#     --output models/h_te_cmu.pt --json out/classifier.json
# Split by subject: every trial is in its subject's split; docs/representation.md.
data:                     # DataConfig fields (motionte_ros/data/dataset.py)
  formats: [amc, bvh, bvh_daz, deepmimic]   # + salsa 60/61, Indian dance 94, DeepMimic
  val_subjects: ['01', '35', '94']          # no recording of theirs trains
  test_subjects: ['02', '05', '09', '131']  # only scored; every other subject trains
include_expmap: true      # the CMU exp-map benchmark's recordings (copies of CMU trials left
                          # out; no subject given): its train files train, its test files
                          # validate. A class needs a training and a validation recording.
feature: bottleneck       # encoder layer classified
history_s: 0.17           # its windows of the last 0.17 s pooled (chosen on validation)
history_pool: mean        # their mean
mean_pose_swaps: 0        # copies of each training recording under another's mean pose
yaw_copies: 0             # copies of each training recording turned about Z at random
input_mean: trial         # the mean pose off its input window: the trial's (online the
recent_mean_s: 0.0        # Predictor's); 'window', 'recent' (this time constant), 'fixed',
                          # 'heading' (turned to face +X)
train_stride_frames: 2
eval_stride_frames: 2
max_windows_per_class: 3000
hidden_units: [50, 20]    # N-50-20-M
epochs: 30
lr: 0.003
batch_size: 256
outlier_weight: 0.5       # 'other' training windows pushed towards a uniform output
unknown_target: 0.95      # threshold: 95% of the validation 'other' windows become unknown
ece_bins: 15
seed: 0
num_threads: 2

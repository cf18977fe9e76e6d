# CMU training data (motionte_ros.data.dataset.DataConfig).  Build with
#   motionte data build --config config/data.yaml
# '' paths: data_root = $MOTIONTE_DATA or ../shared/data beside the repository;
# cache_dir = $MOTIONTE_CACHE or .cache/motionte in the working directory.
data_root: ''
cache_dir: ''
fps: 60.0              # every trial is resampled to this rate (the paper: 60 Hz)
input_frames: 100      # Δt = 100 frames (1.67 s) in ...
output_frames: 100     # ... and out
stride_frames: 10      # frames between consecutive window starts
formats: [amc, bvh]    # 19 trials exist in both: the longer copy is kept, ties go to AMC
# also: bvh_daz, deepmimic, expmap (the exp-map benchmark's train files that are no
# val/test subject's trial; docs/data.md)
# No subject is in two splits (docs/data.md).  Test: walking + dancing (05), running
# (09, too short for a window), jumping (131), and 02's walks, jump and everyday
# 'other' trials (punch, bend and scoop, swordplay, wash self): 22% of the frames.
# Val: varied motion, 01's playground (climb, hang, sit, jump down) and 35's walks
# and runs: 47%.  All other subjects (03 06 07 08 49 135) train.
val_subjects: ['01', '35']
test_subjects: ['02', '05', '09', '131']
# A window pair needs input_frames + output_frames frames (3.3 s): most CMU walks
# and every run are shorter.  drop: leave them out (training default);
# shorter_output: keep those with >= input_frames + min_output_frames frames,
# for evaluation with shorter targets (Dataset.windows(split, output_frames=k));
# keep: keep everything (inspection).
short_trials: drop
min_output_frames: 25
fallback_asf: asfamc/07/07.asf   # subject 03 has no ASF here; any CMU ASF retargets the same

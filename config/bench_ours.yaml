# The 'ours' protocol (motionte_ros/benchmarks/ours.py): evaluate.EvalConfig fields.
#   motionte benchmark ours --config config/bench_ours.yaml \
#     --checkpoint models/h_te_cmu.pt out/models/gru_cmu.pt out/models/simlpe_cmu.pt \
#     --json out/bench_ours.json --png out/bench_ours.png
data:
  fps: 60.0
  input_frames: 100
  output_frames: 100
  stride_frames: 10       # candidate test windows every 10 frames
split: test               # the test subjects of config/data.yaml (never seen in training)
horizons_ms: [80, 160, 320, 400, 560, 1000]
windows_per_action: 500   # seeded (seed 0) windows per action at most
seed: 0
batch_size: 250
num_threads: 2

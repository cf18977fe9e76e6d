# Parameters of the predictor node (motionte_ros/ros/predictor_node.py).
#   ros2 run motionte_ros predictor_node --ros-args --params-file config/predict.yaml
# Every parameter is described in the node (ros2 param describe) and in docs/node.md and docs/node_input.md.
/**/motion_predictor:             # in any namespace (the launch file's namespace argument)
  ros__parameters:
    model_path: ''                # '' = the shipped model (share/motionte_ros/models/*.pt)
    input_topic: skeletons
    input_type: skeleton          # skeleton | kinect_markers | pose_array
    joint_mapping: standard       # standard | azure_kinect | kinect_v2 | zed_body_34 |
                                  # zed_body_38 | mediapipe_33 | 24 comma-separated names
                                  # (a+b, '' missing)
    pose_array_joint_order: ''    # PoseArray only: preset or comma-separated names
    pose_array_body_id: '0'       # PoseArray only: the body_id of its poses
    predict_rate_hz: 60.0         # forecasts per second per body at most
    infer_on_input: true          # forecast in the input callback (lowest latency)
    marker_horizons_ms: [200.0, 500.0, 1000.0]
    markers_rate_hz: 15.0         # 0 = no markers; drawn only while ~/markers has a subscriber
    feature_layer: bottleneck     # lower | bottleneck | upper | ... | '' = none
    classify: true                # ~/action (off with a warning if the model has none)
    smooth_labels: true           # ~/action label of the forward filter over time (else raw)
    uncertainty_samples: 0        # Monte-Carlo dropout passes; 0 = off, else >= 2
    adapt_uncertainty: true       # each body's std follows its own forecasts' errors
    blend: true                   # model / zero / constant velocity by each body's own errors
    blend_learning_rate: 1.0      # per score, weights x exp(-this * error / experts' mean)
    blend_memory_s: 1.0           # time constant of the share every expert keeps, s
    max_bodies: 10
    stale_timeout_s: 1.0
    max_gap_s: 0.5                # a longer gap resets the body's buffer
    warmup: pad                   # pad | wait (see docs/predictor.md for the measured cost)
    root_motion: learned          # learned | held | constant_velocity (the pelvis trajectory)
    input_qos: sensor_data        # sensor_data (best effort) | reliable | best_effort
    output_qos: reliable          # reliable | best_effort | sensor_data
    qos_depth: 100                # queue depth of input and outputs (no silent loss on a slow tick)
    num_threads: 1                # torch CPU threads
    release_gpu_libraries: true   # page out the CUDA build's GPU libraries (~300 MB RSS)
    # Frames (docs/node_input.md, Frames): '' = the input frame as it is.
    fixed_frame: ''               # Z-up frame the model sees and outputs are in (world, odom)
    static_transform_child: ''    # a fixed camera's frame_id: static source; '' = tf2
    static_transform_parent: ''   # '' = fixed_frame
    static_transform_translation_m: [0.0, 0.0, 0.0]     # the camera's origin in the parent
    static_transform_rotation_xyzw: [0.0, 0.0, 0.0, 1.0]  # its orientation in the parent
    transform_timeout_s: 0.05     # tf2: longest wait for a transform at a frame's stamp
    # Diagnostics (docs/node.md, Diagnostics).
    diagnostics_window_s: 10.0    # levels from this recent window, not from totals
    input_rate_min_hz: 10.0       # acceptable input rate per body (set: your tracker's)
    input_rate_max_hz: 250.0
    forecast_rate_min_hz: 10.0
    rate_tolerance: 0.1
    max_forecast_delay_s: 0.5     # forecast stamp older than this at publishing: ERROR

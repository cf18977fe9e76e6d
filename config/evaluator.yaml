# Parameters of the live evaluator (motionte_ros/ros/evaluator_node.py): shared
# by launch/predict.launch.py and scripts/demo.sh.
/**/motionte_evaluator:
  ros__parameters:
    skeleton_topic: skeletons
    forecast_topic: motion_predictor/forecast
    action_topic: motion_predictor/action
    horizons_ms: [80.0, 160.0, 320.0, 400.0, 560.0, 1000.0]
    root_relative: true          # the offline metric: root-relative MPJPE
    max_gap_s: 0.25              # shorter than the replay's loop_gap_s
    publish_period_s: 1.0
    report_path: ''

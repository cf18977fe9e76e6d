# Parameters of the replay node (motionte_ros/ros/replay_node.py): shared by
# launch/replay.launch.py, launch/predict.launch.py and scripts/demo.sh.
/**/motionte_replay:
  ros__parameters:
    # Motion files (any format the data layer reads) or rosbag2 folders;
    # relative paths are tried against the working directory, then the
    # package's share folder (where recordings/ is installed).
    files: [recordings/07_05.amc]
    # body_ids: ['0']            # one per file; default "0", "1", ...
    # offsets_m: [0.0, 0.0, 0.0] # placement x, y, z per file, flat
    topic: skeletons
    frame_id: world
    rate_scale: 1.0
    loop: true
    exit_when_done: true         # with loop false: exit 0 once played
    # Longer than the predictor's max_gap_s (0.5 s), so each wrap resets its
    # buffer instead of showing it a teleporting body.
    loop_gap_s: 1.0
    start_offset_s: 0.0
    publish_fps: 0.0             # 0: the recording's own rate (120 Hz for CMU)
    keep_recorded_stamps: false
    wait_for_subscribers: 0
    bag_topic: ''
    # For files the CMU index does not know (scripts/demo.sh --fps / --asf):
    # fps 0 takes the BVH header's Frame Time (AMC: 120 Hz); asf_path '' an
    # SS.asf beside an .amc file.
    fps: 0.0
    asf_path: ''

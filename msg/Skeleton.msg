# One observed body: 3D joint positions from a tracker or a replayed recording.

# stamp: capture time of the pose (not the publish time); frame_id: the frame
# the positions are expressed in.
std_msgs/Header header

# Stable identifier of the tracked person (e.g. "0", "person_3"); each
# body_id gets its own buffer and forecast.
string body_id

# Name of each joint, in the order of `positions`.  The standard 24-joint
# names (pelvis, left_hip, ..., right_hand) are used directly; other
# trackers' names are mapped by the predictor's joint-name mapping.
string[] joint_names

# Joint positions in metres, in header.frame_id, one per joint_names entry.
geometry_msgs/Point[] positions

# Per-joint detection confidence in [0, 1], same order as joint_names.
# Empty means every joint is valid; 0 means the joint is missing.
float32[] confidence

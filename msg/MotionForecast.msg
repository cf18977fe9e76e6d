# Predicted future joint positions of one body.

# stamp: capture time of the newest observed frame the forecast starts from;
# frame k (k = 0 .. num_frames-1) is predicted for stamp + (k + 1) * frame_period.
# frame_id: the input's frame; positions include the root translation.
std_msgs/Header header

# Identifier of the body (as in the input Skeleton).
string body_id

# Name of the model that produced the forecast (e.g. "h_te").
string model_name

# Joint names, in the order used by `positions`.
string[] joint_names

# Time between consecutive forecast frames.
builtin_interfaces/Duration frame_period

# Number of forecast frames.
uint32 num_frames

# Positions in metres, flat, row-major (frames x joints x 3):
# positions[(k * len(joint_names) + j) * 3 + a] is axis a (0 = x, 1 = y, 2 = z)
# of joint j at forecast frame k.
float32[] positions

# Optional standard deviation of each position value in metres, same layout
# as `positions` (Monte-Carlo dropout, calibrated, scaled per body by its own
# past errors); it describes the pose about the root, not the root's own
# motion; empty when not computed.
float32[] uncertainty

# Per-body online expert blend (parameter `blend`, default on; online/blend.py):
# the published positions are, per frame k, the weighted sum of the experts'
# forecasts, each weight following that expert's recent error on this body.
# blend_experts names the experts, in the order of the rows of blend_weights:
# "model", "zero_velocity" (the last pose held), "constant_velocity" (every
# joint moved on at its recent velocity).  blend_weights is flat, row-major
# (experts x frames): blend_weights[e * num_frames + k] is expert e's weight at
# forecast frame k; each frame's weights sum to 1.  Both empty when blend is off.
string[] blend_experts
float32[] blend_weights

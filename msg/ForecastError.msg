# Running error of one body's forecasts against the frames that arrived later.

# stamp: time the error was last updated; frame_id: the forecasts' frame.
std_msgs/Header header

# Identifier of the body (as in the input Skeleton).
string body_id

# Model whose forecasts are scored.
string model_name

# Horizons scored, in milliseconds after the forecast's stamp.
float32[] horizons_ms

# Mean per-joint Euclidean error in millimetres at each horizon, averaged
# over every forecast matched so far (same order as horizons_ms): the pose
# about the pelvis (root-relative, all joints but the pelvis; the offline
# metric) unless the evaluator's root_relative parameter is false.
float32[] mean_error_mm

# The same in the forecasts' fixed frame over all joints, pelvis included:
# where the body is against where it was forecast to be (global MPJPE).
float32[] global_error_mm

# Number of forecasts matched at each horizon.
uint32[] counts

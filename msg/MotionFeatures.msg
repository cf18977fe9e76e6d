# Activations of one layer of the model for the newest window of one body.

# stamp: capture time of the newest observed frame of the window.
std_msgs/Header header

# Identifier of the body (as in the input Skeleton).
string body_id

# Layer the values come from: "lower", "bottleneck" or "upper".
string layer

# The layer's activations (unitless), in the model's unit order.
float32[] values

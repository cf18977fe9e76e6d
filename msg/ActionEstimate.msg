# Action classification of one body's newest window.

# stamp: capture time of the newest observed frame of the window.
std_msgs/Header header

# Identifier of the body (as in the input Skeleton).
string body_id

# Most probable action and its probability in [0, 1].
string label
float32 confidence

# Every class the classifier knows and its probability (sums to 1),
# in the same order.
string[] labels
float32[] probabilities

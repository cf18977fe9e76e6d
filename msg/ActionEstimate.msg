# Action classification of one body, smoothed over time or of its newest window alone.

# stamp: capture time of the newest observed frame of the window.
std_msgs/Header header

# Identifier of the body (as in the input Skeleton).
string body_id

# The published action: one of `labels`, the last of which is 'unknown'
# (the motion fits none of the classes), and its probability in [0, 1]:
# probabilities[labels.index(label)].
string label
float32 confidence

# True: label, confidence and probabilities come from the predictor's
# forward filter over the labels (a switching prior over time, see
# docs/representation.md). False: from this window alone.
bool smoothed

# The classes the classifier knows, then 'unknown'; `probabilities` is the
# distribution the label was chosen from (sums to 1): the filter's belief
# when smoothed, else raw_probabilities.
string[] labels
float32[] probabilities

# The classifier's own output for this forecast (its input: the features of
# the windows of its last history_s seconds): the calibrated class
# probabilities, in the order of `labels` (the classes sum to 1; the
# 'unknown' entry is 0). Unsmoothed, the
# label is the most probable class, or 'unknown' when that probability is
# below unknown_threshold.
float32[] raw_probabilities
float32 unknown_threshold

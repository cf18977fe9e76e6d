# One body's forecast read against a robot zone (zone_node, online/zone.py).

# stamp: the forecast's stamp (capture time of its newest observed frame);
# frame_id: the forecast's frame, which the zone is given in (fixed_frame).
std_msgs/Header header

# Identifier of the body (as in the forecast).
string body_id

# True when a joint enters the zone within the forecast at `confidence`
# (its forecast mean within margin + z * sigma of the zone, z the one-sided
# Gaussian quantile of `confidence`, sigma the published std), or is in it now.
bool entering

# Seconds from header.stamp to the first forecast frame in which a joint
# enters; 0 when an observed joint is in the zone now; +inf when none enters.
float32 time_to_entry_s

# The joint that enters first (a standard joint name); empty when none.
string entry_joint

# Least distance of any joint's forecast mean (or observed position) to the
# zone, metres, 0 inside it; and its time from header.stamp, seconds.
float32 min_distance_m
float32 min_distance_time_s

# The confidence entries are stated at (parameter `confidence`).
float32 confidence

# slamadapt adaptation event (topic /<ns>/slamadapt/events; reliable, transient-local, keep-last N).
std_msgs/Header header
uint64 sequence_number
string kind
float64 t_s
int64 frame_index
string from_profile
string to_profile
string reason
float64 divergence_intensity
float64 divergence_depth
float64 bound_intensity
float64 bound_depth
string apply_cost
string command
uint64 command_id
string command_origin

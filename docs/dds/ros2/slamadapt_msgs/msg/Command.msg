# Command to a slamadapt runtime (topic /<ns>/slamadapt/commands; reliable, volatile).
# kind: force_profile | release_profile | set_ate_target | pause_gating | resume_gating
std_msgs/Header header
uint64 command_id
string kind
string profile
float64 ate_target_m
string origin

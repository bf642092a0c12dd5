# slamadapt per-frame decision (topic /<ns>/slamadapt/decisions; best-effort, keep-last 5).
std_msgs/Header header
int64 frame_index
uint64 sequence_number
bool kept
string reason
float64 divergence_intensity
float64 divergence_depth
float64 divergence_intensity_consecutive
float64 divergence_depth_consecutive
float64 tau_intensity
float64 tau_depth
float64 battery_soc
string profile
float64 decision_latency_ms
float64 gate_measure
float64 gate_tau
float64 keep_fraction

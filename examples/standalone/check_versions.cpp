// Links every installed slamadapt library and prints the version each was built as.
#include <cstdio>

extern "C" const char* slamadapt_base_version();
extern "C" const char* slamadapt_sources_version();
extern "C" const char* slamadapt_divergence_version();
extern "C" const char* slamadapt_core_version();
extern "C" const char* slamadapt_report_version();
extern "C" const char* slamadapt_dds_version();
extern "C" const char* slamadapt_lab_version();
extern "C" const char* slamadapt_policies_version();
extern "C" const char* slamadapt_profiles_version();
extern "C" const char* slamadapt_slam_version();

int main() {
  std::printf(
      "base %s, sources %s, divergence %s, core %s, report %s, dds %s, lab %s, policies %s, profiles %s, slam %s\n",
      slamadapt_base_version(), slamadapt_sources_version(), slamadapt_divergence_version(), slamadapt_core_version(),
      slamadapt_report_version(), slamadapt_dds_version(), slamadapt_lab_version(), slamadapt_policies_version(),
      slamadapt_profiles_version(), slamadapt_slam_version());
  return 0;
}

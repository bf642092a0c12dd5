// Links every installed slamadapt library and prints the version each was built as.
#include <cstdio>

extern "C" const char* slamadapt_runtime_version();
extern "C" const char* slamadapt_policies_version();
extern "C" const char* slamadapt_profiles_version();
extern "C" const char* slamadapt_slam_version();

int main() {
  std::printf("runtime %s, policies %s, profiles %s, slam %s\n", slamadapt_runtime_version(),
              slamadapt_policies_version(), slamadapt_profiles_version(), slamadapt_slam_version());
  return 0;
}

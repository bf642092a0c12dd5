/* A plugin built for a future ABI version: the loader must refuse it with a clear message. */
#include "slamadapt/slam/plugin_abi.h"

static const slamadapt_plugin_api kApi = {
    SLAMADAPT_PLUGIN_ABI_VERSION + 41u, sizeof(slamadapt_plugin_api), "wrong-abi",
    "test plugin with a mismatched ABI version", 0, 0, 0, 0, 0, 0, 0, 0};

SLAMADAPT_PLUGIN_EXPORT const slamadapt_plugin_api* slamadapt_plugin_entry(uint32_t host) {
  (void)host;
  return &kApi;
}

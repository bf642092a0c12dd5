/* A shared library without the plugin entry point: the loader must say the symbol is missing. */
#include "slamadapt/slam/plugin_abi.h"

SLAMADAPT_PLUGIN_EXPORT int not_a_slamadapt_plugin(void) { return 42; }

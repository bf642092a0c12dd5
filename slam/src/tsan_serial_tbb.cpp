// Under ThreadSanitizer (the `tsan` preset defines SLAMADAPT_TSAN) every process that loads this
// library runs oneTBB on one thread. Debian's libtbb is not instrumented: its work-stealing
// scheduler synchronises through atomics TSan cannot see, so every tbb::parallel_for reports races
// inside TBB's own headers (partitioner.h, task nodes) that are not races. With one thread the
// parallel bodies run on the calling thread; what TSan is for here — the runtime's stages, queues
// and the DDS bridge, our own std::threads — is checked in full. The bodies' memory accesses are
// still checked by the ASan + UBSan stage. In every other build this file is empty.
#if defined(SLAMADAPT_TSAN)
#include <tbb/global_control.h>

namespace slamadapt::slam::detail {
namespace {
// Constructed when the library is loaded (before main), alive until the process exits.
const tbb::global_control serial_tbb(tbb::global_control::max_allowed_parallelism, 1);
}  // namespace
}  // namespace slamadapt::slam::detail
#endif

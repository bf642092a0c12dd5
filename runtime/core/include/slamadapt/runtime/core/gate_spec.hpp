// Gate specs: one string names a gating policy, the same in `slamadapt run --gate` and in
// `slamadapt gate-eval --gates`.
//
//   divergence          the paper's rule: delta_I >= tau_I or delta_D >= tau_D (thresholds by the
//                       battery law; --tau-i / --tau-d)
//   every               every frame
//   fixed:K[:P]         the throttle: frames P, P + K, P + 2K, ... (phase P in [0, K), default 0)
//   budget[:M1+M2...]   a keep budget held by a controller on a motion measure against the last
//                       kept frame (measures by name, e.g. budget:photometric+flow; without a list:
//                       RuntimeOptions' default); the fraction is GateOptions::budget.keep_fraction;
//                       a suffix @guard turns the tracking guard (SLAM's closed loop) on; a suffix
//                       @path sums the measure frame to frame since the last kept frame instead
//                       (policies::BudgetRule::kPath); both may be given, in either order.
//                       "budget" alone is the default gate, RuntimeOptions' default measures and
//                       rule (today budget:align@path); with a measure list and no @path the rule
//                       is the threshold one (so budget:photometric means what it meant in tables)
//
// Bad specs throw std::invalid_argument naming the spec and what was expected.
#pragma once

#include <string>
#include <string_view>

#include "slamadapt/runtime/core/runtime.hpp"

namespace slamadapt::runtime {

/// Sets options.gate.mode (and keep_every / keep_phase, or budget_measures) from `spec`.
void apply_gate_spec(std::string_view spec, RuntimeOptions& options);

/// The spec of options' gate (the inverse of apply_gate_spec, for logs and tables).
[[nodiscard]] std::string gate_spec(const RuntimeOptions& options);

}  // namespace slamadapt::runtime

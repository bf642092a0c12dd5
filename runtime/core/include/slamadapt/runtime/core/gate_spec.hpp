// Gate specs: one string names a gating policy, the same in `slamadapt run --gate` and in
// `slamadapt gate-eval --gates`.
//   divergence          the paper's rule: delta_I >= tau_I or delta_D >= tau_D (battery law)
//   every               every frame
//   fixed:K[:P]         the throttle: frames P, P + K, P + 2K, ... (phase P in [0, K), default 0)
//   budget[:M1+M2...]   a keep budget (GateOptions::budget.keep_fraction) on motion measures by
//     [@path][@guard]   name, e.g. budget:photometric+flow; @path sums them frame to frame
//                       (BudgetRule::kPath), @guard turns the tracking guard on (either order).
//                       "budget" alone is RuntimeOptions' default (budget:align@path); a measure
//                       list without @path uses the threshold rule.
// Bad specs throw std::invalid_argument naming the spec and what was expected. Modes:
// docs/policies.md, "Modes".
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

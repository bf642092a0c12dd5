#include "slamadapt/runtime/core/gate_spec.hpp"

#include <limits>
#include <stdexcept>
#include <string>

#include "slamadapt/base/parse_number.hpp"

namespace slamadapt::runtime {
namespace {

int parse_int(std::string_view spec, std::string_view text, const char* what) {
  return int(parse_integer(text, "gate '" + std::string(spec) + "': " + what,
                           NumberRule::integer_in(0, std::numeric_limits<int>::max())));
}

}  // namespace

void apply_gate_spec(std::string_view spec_in, RuntimeOptions& o) {
  std::string_view spec = spec_in;
  // Suffixes of budget gates, in any order: @guard, @path.
  bool guard = false, path = false;
  for (;;) {
    const auto at = spec.rfind('@');
    if (at == std::string_view::npos || at == 0) break;
    const std::string_view suffix = spec.substr(at + 1);
    bool& flag = suffix == "guard" ? guard : path;
    if ((suffix != "guard" && suffix != "path") || flag) {
      throw std::invalid_argument("gate '" + std::string(spec_in) + "': unknown or repeated suffix '@" +
                                  std::string(suffix) + "' (expected @guard and/or @path)");
    }
    flag = true;
    spec = spec.substr(0, at);
  }
  if ((guard || path) && !spec.starts_with("budget")) {
    throw std::invalid_argument("gate '" + std::string(spec_in) +
                                "': @guard and @path apply to budget gates only");
  }
  const auto colon = spec.find(':');
  const std::string_view kind = spec.substr(0, colon);
  const std::string_view rest = colon == std::string_view::npos ? "" : spec.substr(colon + 1);
  if (kind == "divergence" && rest.empty()) {
    o.gate.mode = policies::GateMode::kDivergence;
  } else if (kind == "every" && rest.empty()) {
    o.gate.mode = policies::GateMode::kEveryFrame;
  } else if (kind == "fixed" && !rest.empty()) {
    const auto c2 = rest.find(':');
    const int k = parse_int(spec, rest.substr(0, c2), "K");
    const int p = c2 == std::string_view::npos ? 0 : parse_int(spec, rest.substr(c2 + 1), "P");
    if (k < 1 || p < 0 || p >= k) {
      throw std::invalid_argument("gate '" + std::string(spec) +
                                  "': expected fixed:K[:P] with K >= 1 and 0 <= P < K");
    }
    o.gate.mode = policies::GateMode::kFixedRate;
    o.gate.keep_every = k;
    o.gate.keep_phase = p;
  } else if (kind == "budget") {
    o.gate.mode = policies::GateMode::kBudget;
    if (!rest.empty()) {
      o.budget_measures.clear();
      std::size_t start = 0;
      while (start <= rest.size()) {
        const auto plus = std::min(rest.find('+', start), rest.size());
        const std::string_view name = rest.substr(start, plus - start);
        const auto m = parse_measure(name);
        if (!m) {
          throw std::invalid_argument("gate '" + std::string(spec) + "': unknown measure '" +
                                      std::string(name) + "' (see slamadapt divergence --help)");
        }
        o.budget_measures.push_back(*m);
        start = plus + 1;
      }
    }
    o.gate.tracking_guard = guard;
    // "budget" alone is the default gate (measures and rule); a measure list takes the threshold
    // rule unless @path is given, so that a spec keeps the meaning it had in published tables.
    if (rest.empty()) {
      const RuntimeOptions defaults;
      o.budget_measures = defaults.budget_measures;
      o.gate.budget.rule = path ? policies::BudgetRule::kPath : defaults.gate.budget.rule;
    } else {
      o.gate.budget.rule = path ? policies::BudgetRule::kPath : policies::BudgetRule::kThreshold;
    }
  } else {
    throw std::invalid_argument("gate '" + std::string(spec) +
                                "': expected divergence, every, fixed:K[:P] or budget[:M1+M2...]");
  }
}

std::string gate_spec(const RuntimeOptions& o) {
  switch (o.gate.mode) {
    case policies::GateMode::kDivergence: return "divergence";
    case policies::GateMode::kEveryFrame: return "every";
    case policies::GateMode::kFixedRate:
    {
      std::string s = "fixed:";
      s.append(std::to_string(o.gate.keep_every));
      if (o.gate.keep_phase != 0) s.append(":").append(std::to_string(o.gate.keep_phase));
      return s;
    }
    case policies::GateMode::kBudget: {
      std::string s = "budget:";
      for (std::size_t i = 0; i < o.budget_measures.size(); ++i) {
        if (i != 0) s.push_back('+');
        s.append(to_string(o.budget_measures[i]));
      }
      if (o.gate.budget.rule == policies::BudgetRule::kPath) s.append("@path");
      if (o.gate.tracking_guard) s.append("@guard");
      return s;
    }
  }
  return "unknown";
}

}  // namespace slamadapt::runtime

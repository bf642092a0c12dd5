// Samplers of the design space, objectives and Pareto fronts of sample records.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <numbers>

#include "slamadapt/profiles/dse.hpp"
#include "slamadapt/profiles/pareto.hpp"

namespace slamadapt::profiles {

namespace {

// SplitMix64: a small, portable generator, so that a seed gives the same samples everywhere
// (std:: distributions are not specified bit-exactly across standard libraries).
class Rng {
 public:
  Rng(std::uint64_t seed, std::uint64_t stream) : state_(seed * 0x9E3779B97F4A7C15ULL + stream) {
    for (int i = 0; i < 4; ++i) (void)next();
  }
  std::uint64_t next() {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
  }
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }  ///< [0, 1)
  std::size_t index(std::size_t n) { return static_cast<std::size_t>(uniform() * double(n)); }
  double normal() {
    const double u1 = 1.0 - uniform();  // (0, 1]
    const double u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
  }

 private:
  std::uint64_t state_;
};

slam::ParamValue range_value(const ParamDim& dim, double x) {
  x = std::clamp(x, dim.min, dim.max);
  if (dim.type == slam::ParamType::kInt) {
    return static_cast<std::int64_t>(std::clamp(std::round(x), dim.min, dim.max));
  }
  return x;
}

double to_unit(const ParamDim& dim, double v) {
  if (dim.max == dim.min) return 0.0;
  if (dim.log_scale) return (std::log(v) - std::log(dim.min)) / (std::log(dim.max) - std::log(dim.min));
  return (v - dim.min) / (dim.max - dim.min);
}

double from_unit(const ParamDim& dim, double u) {
  u = std::clamp(u, 0.0, 1.0);
  if (dim.log_scale) return std::exp(std::log(dim.min) + u * (std::log(dim.max) - std::log(dim.min)));
  return dim.min + u * (dim.max - dim.min);
}

slam::ParamValue random_value(const ParamDim& dim, Rng& rng) {
  if (dim.kind == ParamDim::Kind::kChoices) return dim.choices[rng.index(dim.choices.size())];
  if (dim.type == slam::ParamType::kInt) {
    // Uniform over the integers of the range (in log space: over the rounded log-uniform value).
    if (!dim.log_scale) {
      const auto count = static_cast<std::size_t>(dim.max - dim.min) + 1;
      return static_cast<std::int64_t>(dim.min) + static_cast<std::int64_t>(rng.index(count));
    }
  }
  return range_value(dim, from_unit(dim, rng.uniform()));
}

double numeric(const slam::ParamValue& v) {
  if (const auto* i = std::get_if<std::int64_t>(&v)) return static_cast<double>(*i);
  if (const auto* d = std::get_if<double>(&v)) return *d;
  return 0.0;
}

}  // namespace

SamplerKind parse_sampler(std::string_view name) {
  if (name == "random") return SamplerKind::kRandom;
  if (name == "refine") return SamplerKind::kRefine;
  throw DseError("unknown sampler '" + std::string(name) + "' (expected random or refine)");
}

std::string sampler_name(SamplerKind kind) {
  return kind == SamplerKind::kRandom ? "random" : "refine";
}

void SamplerOptions::validate() const {
  if (!(initial_fraction > 0.0 && initial_fraction <= 1.0)) {
    throw DseError("sampler initial_fraction must be in (0, 1], got " +
                   std::to_string(initial_fraction));
  }
  if (!(step > 0.0 && step <= 1.0)) {
    throw DseError("sampler step must be in (0, 1], got " + std::to_string(step));
  }
  if (objectives.empty()) throw DseError("sampler needs at least one objective");
}

Sampler::Sampler(const ParamSpace& space, SamplerOptions options)
    : space_(space), options_(std::move(options)), base_(default_params(space.descriptions)) {
  options_.validate();
  if (space_.keep_every.empty()) throw DseError("parameter space has no keep_every value");
  for (const auto& [name, value] : space_.fixed) base_[name] = value;
}

SamplePoint Sampler::random_point(std::int64_t id) const {
  Rng rng(options_.seed, static_cast<std::uint64_t>(id));
  SamplePoint point;
  point.id = id;
  point.origin = "random";
  point.params = base_;
  for (const ParamDim& dim : space_.dims) point.params[dim.name] = random_value(dim, rng);
  point.keep_every = space_.keep_every[rng.index(space_.keep_every.size())];
  return point;
}

SamplePoint Sampler::refine_point(std::int64_t id, std::span<const SampleRecord> done) const {
  const std::vector<std::size_t> front = pareto_front(done, options_.objectives);
  if (front.empty()) return random_point(id);
  Rng rng(options_.seed ^ 0x5EEDF00DULL, static_cast<std::uint64_t>(id));
  const SampleRecord& parent = done[front[rng.index(front.size())]];
  SamplePoint point;
  point.id = id;
  point.origin = "refine";
  point.params = parent.point.params;
  for (const auto& [name, value] : space_.fixed) point.params[name] = value;
  point.keep_every = parent.point.keep_every;
  // Perturb one coordinate surely and each other with probability 1/(d+1), d = dims + drop rate.
  const std::size_t coordinates = space_.dims.size() + (space_.keep_every.size() > 1 ? 1 : 0);
  if (coordinates == 0) return point;
  const std::size_t sure = rng.index(coordinates);
  const double p_other = 1.0 / static_cast<double>(coordinates + 1);
  for (std::size_t c = 0; c < coordinates; ++c) {
    if (c != sure && rng.uniform() >= p_other) continue;
    if (c == space_.dims.size()) {
      // The drop rate moves to a neighbouring value.
      const auto& ks = space_.keep_every;
      const auto at = static_cast<std::size_t>(
          std::find(ks.begin(), ks.end(), point.keep_every) - ks.begin());
      std::size_t to = at;
      if (at >= ks.size()) {
        to = rng.index(ks.size());
      } else if (at == 0) {
        to = 1;
      } else if (at + 1 == ks.size()) {
        to = at - 1;
      } else {
        to = rng.uniform() < 0.5 ? at - 1 : at + 1;
      }
      point.keep_every = ks[to];
      continue;
    }
    const ParamDim& dim = space_.dims[c];
    slam::ParamValue& value = point.params[dim.name];
    if (dim.kind == ParamDim::Kind::kChoices) {
      if (dim.choices.size() > 1) {
        // Another choice, uniformly.
        std::size_t current = 0;
        for (std::size_t i = 0; i < dim.choices.size(); ++i) {
          if (dim.choices[i] == value) current = i;
        }
        const std::size_t shift = 1 + rng.index(dim.choices.size() - 1);
        value = dim.choices[(current + shift) % dim.choices.size()];
      }
      continue;
    }
    const double u = to_unit(dim, std::clamp(numeric(value), dim.min, dim.max));
    // Reflect at the range's ends rather than clamp, so that a point at a bound moves too.
    double moved = u + options_.step * rng.normal();
    while (moved < 0.0 || moved > 1.0) moved = moved < 0.0 ? -moved : 2.0 - moved;
    slam::ParamValue next = range_value(dim, from_unit(dim, moved));
    if (dim.type == slam::ParamType::kInt && next == value && dim.max > dim.min) {
      // A small step rounded back to the same integer: move by one instead.
      const auto v = std::get<std::int64_t>(value);
      const bool up = (rng.uniform() < 0.5 && v < dim.max) || v <= dim.min;
      next = v + (up ? 1 : -1);
    }
    value = next;
  }
  return point;
}

SamplePoint Sampler::propose(std::int64_t id, std::int64_t budget,
                             std::span<const SampleRecord> done) const {
  const auto defaults = static_cast<std::int64_t>(space_.keep_every.size());
  if (id < defaults) {
    SamplePoint point;
    point.id = id;
    point.origin = "default";
    point.params = base_;
    point.keep_every = space_.keep_every[static_cast<std::size_t>(id)];
    return point;
  }
  if (options_.kind == SamplerKind::kRandom) return random_point(id);
  const auto initial = std::max<std::int64_t>(
      defaults + 1, static_cast<std::int64_t>(std::ceil(options_.initial_fraction * double(budget))));
  if (id < initial) return random_point(id);
  return refine_point(id, done);
}

Shard Shard::parse(std::string_view text) {
  const std::string t(text);
  const auto slash = t.find('/');
  Shard shard;
  auto bad = [&] {
    return DseError("--shard '" + t + "': expected i/n with 0 <= i < n (e.g. 0/4)");
  };
  if (slash == std::string::npos) throw bad();
  const auto r1 = std::from_chars(t.data(), t.data() + slash, shard.index);
  const auto r2 = std::from_chars(t.data() + slash + 1, t.data() + t.size(), shard.count);
  if (r1.ec != std::errc() || r1.ptr != t.data() + slash || r2.ec != std::errc() ||
      r2.ptr != t.data() + t.size() || shard.count < 1 || shard.index < 0 ||
      shard.index >= shard.count) {
    throw bad();
  }
  return shard;
}

std::vector<Objective> parse_objectives(std::string_view list) {
  std::vector<Objective> objectives;
  std::string text(list);
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t end = std::min(text.find(',', start), text.size());
    const std::string name = text.substr(start, end - start);
    Objective o;
    if (name == "ate") {
      o = Objective::kAte;
    } else if (name == "time") {
      o = Objective::kTime;
    } else if (name == "memory") {
      o = Objective::kMemory;
    } else if (name == "energy") {
      o = Objective::kEnergy;
    } else {
      throw DseError("unknown objective '" + name + "' in '" + text +
                     "' (expected a comma-separated list of ate, time, memory, energy)");
    }
    if (std::find(objectives.begin(), objectives.end(), o) != objectives.end()) {
      throw DseError("objective '" + name + "' given twice in '" + text + "'");
    }
    objectives.push_back(o);
    start = end + 1;
  }
  return objectives;
}

std::string objective_name(Objective objective) {
  switch (objective) {
    case Objective::kAte: return "ate";
    case Objective::kTime: return "time";
    case Objective::kMemory: return "memory";
    case Objective::kEnergy: return "energy";
  }
  return "?";
}

double objective_value(const SampleRecord& record, Objective objective) {
  switch (objective) {
    case Objective::kAte: return record.ate_m;
    case Objective::kTime: return record.time_per_frame_ms;
    case Objective::kMemory: return record.memory_mb;
    case Objective::kEnergy: return record.energy_j_per_frame;
  }
  return SampleRecord::kNaN;
}

ObjectiveTable objective_table(std::span<const SampleRecord> records,
                               std::span<const Objective> objectives) {
  ObjectiveTable table;
  for (std::size_t i = 0; i < records.size(); ++i) {
    if (!records[i].ok) continue;
    std::vector<double> p;
    bool finite = true;
    for (Objective o : objectives) {
      p.push_back(objective_value(records[i], o));
      finite = finite && std::isfinite(p.back());
    }
    if (!finite) continue;
    table.points.push_back(std::move(p));
    table.record_index.push_back(i);
  }
  return table;
}

std::vector<std::size_t> pareto_front(std::span<const SampleRecord> records,
                                      std::span<const Objective> objectives) {
  const ObjectiveTable table = objective_table(records, objectives);
  std::vector<std::size_t> front;
  for (std::size_t k : non_dominated(table.points)) front.push_back(table.record_index[k]);
  std::sort(front.begin(), front.end(), [&](std::size_t a, std::size_t b) {
    if (records[a].ate_m != records[b].ate_m) return records[a].ate_m < records[b].ate_m;
    return records[a].point.id < records[b].point.id;
  });
  return front;
}

}  // namespace slamadapt::profiles

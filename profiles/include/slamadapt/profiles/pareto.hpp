// Pareto dominance, non-dominated fronts and hypervolume, for the design space exploration.
//
// Every objective is minimised (ATE, time per frame, memory, energy). A point is a vector of d
// objective values; all points passed to one call have the same d. Non-finite values (a failed
// sample has no ATE) must be filtered out by the caller: they are a precondition violation here.
//
// Hypervolume is the Lebesgue measure of the region dominated by the points and bounded above by a
// reference point r (the region { y : p <= y <= r for some point p }). It is computed exactly by
// slicing along the last objective (HSO, While et al. 2006): sort the points by their last
// coordinate; between two consecutive values z_k < z_{k+1} the dominated region is a (d-1)-dim
// front of the points with last coordinate <= z_k, extruded by z_{k+1} - z_k. Cost is about
// O(n^(d-1) log n), fine for the fronts a DSE produces (tens of points, d <= 4).
#pragma once

#include <cstddef>
#include <span>
#include <vector>

namespace slamadapt::profiles {

using ObjectivePoint = std::vector<double>;

/// True when `a` is no worse than `b` in every objective and strictly better in at least one.
[[nodiscard]] bool dominates(std::span<const double> a, std::span<const double> b);

/// Indices of the points no other point dominates, in input order. Duplicated points are all kept
/// (neither dominates the other).
[[nodiscard]] std::vector<std::size_t> non_dominated(const std::vector<ObjectivePoint>& points);

/// Exact hypervolume of `points` with respect to `reference` (see the header comment). Points that
/// do not strictly dominate the reference in every coordinate contribute only what lies inside the
/// reference box (nothing, if any coordinate is >= the reference's).
[[nodiscard]] double hypervolume(const std::vector<ObjectivePoint>& points,
                                 std::span<const double> reference);

}  // namespace slamadapt::profiles

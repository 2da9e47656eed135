#include "limo/sim/metrics/association.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace limo::sim::metrics {
namespace {

/// Index of the stamp in the sorted `stamps` closest to t (the first of equally close ones,
/// as numpy's argmin over |stamps - t|).
std::size_t closest(const std::vector<double>& stamps, double shift, double t) {
  const auto it = std::lower_bound(stamps.begin(), stamps.end(), t,
                                   [shift](double s, double value) { return s + shift < value; });
  std::size_t j = static_cast<std::size_t>(it - stamps.begin());
  if (j == stamps.size()) return j - 1;
  if (j > 0 && std::abs(stamps[j - 1] + shift - t) <= std::abs(stamps[j] + shift - t)) --j;
  return j;
}

}  // namespace

Association associate(const Trajectory& gt, const Trajectory& est,
                      const AssociationConfig& config) {
  gt.check();
  est.check();
  // evo iterates the shorter trajectory and searches the longer one; the offset moves the
  // estimate's stamps (negated when the estimate is the one iterated).
  const bool est_longer = est.size() > gt.size();
  const Trajectory& shorter = est_longer ? gt : est;
  const Trajectory& longer = est_longer ? est : gt;
  const double shift = est_longer ? config.offset_s : -config.offset_s;

  Association out;
  out.max_pairs = shorter.size();
  for (std::size_t i = 0; i < shorter.size() && !longer.empty(); ++i) {
    const double t = shorter.stamps[i];
    const std::size_t j = closest(longer.stamps, shift, t);
    if (std::abs(longer.stamps[j] + shift - t) <= config.max_diff_s)
      out.pairs.emplace_back(est_longer ? i : j, est_longer ? j : i);
  }
  if (out.pairs.empty())
    throw std::invalid_argument(
        "no matching timestamps between ground truth and estimate (max diff " +
        std::to_string(config.max_diff_s) + " s, offset " + std::to_string(config.offset_s) +
        " s)");
  for (const auto& [i, j] : out.pairs) {
    out.gt.push_back(gt.stamps[i], gt.poses[i]);
    out.est.push_back(est.stamps[j], est.poses[j]);
  }
  return out;
}

}  // namespace limo::sim::metrics

// Dotted-path lookups in a metrics JSON ("error.ate_rmse_m"): the one place that walks them,
// for criteria, sweeps, summaries and comparisons.
#pragma once

#include <cmath>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

namespace limo::sim::common {

/// The node at a dotted path, or nullptr when a part is missing or not an object.
const nlohmann::ordered_json* node_at(const nlohmann::ordered_json& j, const std::string& path);

/// The finite number at a dotted path, or nullopt (absent, null, not a number, NaN/inf).
std::optional<double> number_at(const nlohmann::ordered_json& j, const std::string& path);

/// The number at a dotted path (infinities included), NaN when there is none.
double metric_at(const nlohmann::ordered_json& j, const std::string& path);

/// A figure for a metrics JSON: v, or null when it is not finite (nothing to measure).
inline nlohmann::ordered_json json_number(double v) {
  return std::isfinite(v) ? nlohmann::ordered_json(v) : nlohmann::ordered_json(nullptr);
}

}  // namespace limo::sim::common

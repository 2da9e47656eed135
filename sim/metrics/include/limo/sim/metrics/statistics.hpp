// Summary statistics of error series.
#pragma once

#include <cstddef>
#include <vector>

namespace limo::sim::metrics {

/// The figures evo prints for an error series. All NaN when the series is empty.
struct ErrorStats {
  std::size_t count = 0;
  double rmse = 0.0;
  double mean = 0.0;
  double median = 0.0;
  double std = 0.0;  ///< population standard deviation (as numpy's default)
  double min = 0.0;
  double max = 0.0;
  double sse = 0.0;  ///< sum of squares
};

ErrorStats error_stats(const std::vector<double>& errors);

/// Percentile p in [0, 100] with linear interpolation between order statistics
/// (numpy's default). NaN for an empty input; throws std::invalid_argument for p outside.
double percentile(std::vector<double> values, double p);

/// sqrt(mean(x^2)); NaN for an empty input.
double rms(const std::vector<double>& values);

}  // namespace limo::sim::metrics

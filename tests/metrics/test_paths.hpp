// Where the tests find the repository's data files.
#pragma once

#include <string>

namespace limo::sim::metrics::test {

inline std::string tum_dir() {
  return std::string(LIMO_SOURCE_DIR) + "/tests/data/tum_fr1_xyz/";
}
inline std::string tum_gt() {
  return tum_dir() + "freiburg1_xyz-groundtruth.txt";
}
inline std::string tum_est() {
  return tum_dir() + "freiburg1_xyz-rgbdslam.txt";
}

}  // namespace limo::sim::metrics::test

// The static reference tree of the map benchmarks: nanoflann's kd-tree over a point vector
// (bench_ikd_tree, bench_map).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <nanoflann.hpp>

namespace limo::bench {

/// nanoflann's dataset adaptor over the points.
struct Cloud {
  std::vector<Eigen::Vector3f> pts;
  std::size_t kdtree_get_point_count() const { return pts.size(); }
  float kdtree_get_pt(std::size_t i, std::size_t d) const { return pts[i][int(d)]; }
  template <class B>
  bool kdtree_get_bbox(B&) const {
    return false;  // let nanoflann compute the bounding box
  }
};
using StaticTree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, Cloud>,
                                                       Cloud, 3, std::uint32_t>;

}  // namespace limo::bench

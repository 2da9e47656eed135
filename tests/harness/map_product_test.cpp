// The map as a product: cone matching and its figures on hand-built cone sets (offsets,
// misses, false and miscoloured cones chosen so the figures are known), and the cone map's
// files read back by the track importers (EUFS CSV, FSSIM YAML) unchanged.
#include "harness/map_product.hpp"

#include <gtest/gtest.h>

#include <unistd.h>
#include <algorithm>
#include <filesystem>

#include "limo/sim/world/track_io.hpp"

namespace fs = std::filesystem;
namespace h = limo::sim::harness;
namespace w = limo::sim::world;
using limo::ConeColour;
using limo::MappedCone;

namespace {

const fs::path kRepo = LIMO_SOURCE_DIR;

MappedCone cone(double x, double y, ConeColour c) {
  MappedCone m;
  m.xy = {x, y};
  m.colour = c;
  return m;
}

limo::sim::metrics::Trajectory line_from(double x0, double x1) {
  limo::sim::metrics::Trajectory t;
  for (double x = x0; x <= x1; x += 0.5) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = Eigen::Vector3d(x, 0, 0.3);
    t.push_back(x, T);
  }
  return t;
}

TEST(ConeScore, FiguresOfAHandBuiltConeMap) {
  w::Track track;
  track.cones = {{{0, 2}, w::ConeType::kBlue},  {{0, -2}, w::ConeType::kYellow},
                 {{5, 2}, w::ConeType::kBlue},  {{5, -2}, w::ConeType::kYellow},
                 {{10, 2}, w::ConeType::kBlue}, {{10, -2}, w::ConeType::kYellow},
                 {{80, 2}, w::ConeType::kBlue}};  // never within 12 m of the car
  const std::vector<MappedCone> est = {
      cone(0.01, 2, ConeColour::kBlue),       // 1 cm
      cone(0, -2.03, ConeColour::kYellow),    // 3 cm
      cone(5.02, 2, ConeColour::kYellow),     // 2 cm, wrong colour
      cone(5, -2.04, ConeColour::kYellow),    // 4 cm
      cone(10.0, 2.05, ConeColour::kBlue),    // 5 cm
      cone(10.3, -2.0, ConeColour::kYellow),  // 30 cm: still a match (radius 0.5 m)
      cone(7.5, 0.0, ConeColour::kOrange),    // nothing there: false
      cone(0.2, 2.1, ConeColour::kBlue)};     // a second estimate of the first cone: false
  const h::ConeMatch m = h::match_cones(est, track, line_from(-5, 15), 12.0);
  EXPECT_EQ(m.true_of_estimate, (std::vector<int>{0, 1, 2, 3, 4, 5, -1, -1}));
  EXPECT_EQ(std::count(m.visible.begin(), m.visible.end(), true), 6);
  const auto j = h::cones_block(est, track, m);
  EXPECT_EQ(j["matched"], 6);
  EXPECT_EQ(j["false_cones"], 2);
  EXPECT_DOUBLE_EQ(j["recall"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(j["colour_accuracy"].get<double>(), 5.0 / 6.0);
  // Errors 1, 2, 3, 4, 5, 30 cm: median 3.5 cm; p95 at rank 0.95 (n - 1) = 4.75 by linear
  // interpolation: 5 + 0.75 * 25 cm.
  EXPECT_NEAR(j["pos_err_p50_m"].get<double>(), 0.035, 1e-9);
  EXPECT_NEAR(j["pos_err_p95_m"].get<double>(), 0.2375, 1e-9);
  EXPECT_EQ(j["confusion"]["blue"]["yellow"], 1);
  EXPECT_EQ(j["confusion"]["blue"]["blue"], 2);
  // Beyond the match radius nothing matches; a shorter drive sees fewer cones.
  const h::ConeMatch far = h::match_cones(est, track, line_from(-5, 0), 12.0, 0.02);
  EXPECT_EQ(far.true_of_estimate, (std::vector<int>{0, -1, 2, -1, -1, -1, -1, -1}));
  EXPECT_EQ(std::count(far.visible.begin(), far.visible.end(), true), 6);
  const h::ConeMatch near = h::match_cones(est, track, line_from(-5, -4), 5.0);
  EXPECT_EQ(std::count(near.visible.begin(), near.visible.end(), true), 2);
}

TEST(ConeFiles, AreReadBackByTheTrackImporters) {
  const w::Track truth = w::load_track((kRepo / "scenes/tracks/fssim_FSG.yaml").string());
  std::vector<MappedCone> cones = h::true_cones(truth);
  cones.push_back(cone(123.25, -45.5, ConeColour::kUnknown));
  cones.push_back(cone(-7.125, 3.0625, ConeColour::kUnknown));
  const fs::path dir =
      fs::temp_directory_path() / ("limo_cone_files_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  h::write_cones_eufs_csv(dir / "cones.csv", cones, truth.start);
  h::write_cones_fssim_yaml(dir / "cones.yaml", cones, truth.start);
  auto key = [](const Eigen::Vector2d& p) { return std::pair{p.x(), p.y()}; };
  for (const char* file : {"cones.csv", "cones.yaml"}) {
    const w::Track back = w::load_track((dir / file).string());
    ASSERT_EQ(back.cones.size(), truth.cones.size()) << file;
    std::vector<std::tuple<double, double, int>> a, b;
    for (const w::Cone& c : truth.cones) a.emplace_back(c.xy.x(), c.xy.y(), int(c.type));
    for (const w::Cone& c : back.cones) b.emplace_back(c.xy.x(), c.xy.y(), int(c.type));
    std::sort(a.begin(), a.end());
    std::sort(b.begin(), b.end());
    for (std::size_t k = 0; k < a.size(); ++k) {
      EXPECT_NEAR(std::get<0>(a[k]), std::get<0>(b[k]), 1e-7) << file;
      EXPECT_NEAR(std::get<1>(a[k]), std::get<1>(b[k]), 1e-7) << file;
      EXPECT_EQ(std::get<2>(a[k]), std::get<2>(b[k])) << file;
    }
    ASSERT_EQ(back.unknown_cones.size(), 2u) << file;
    std::vector<std::pair<double, double>> u;
    for (const auto& p : back.unknown_cones) u.push_back(key(p));
    std::sort(u.begin(), u.end());
    EXPECT_EQ(u[0], (std::pair{-7.125, 3.0625}));
    EXPECT_EQ(u[1], (std::pair{123.25, -45.5}));
    EXPECT_NEAR(back.start.xy.x(), truth.start.xy.x(), 1e-7);
    EXPECT_NEAR(back.start.yaw, truth.start.yaw, 1e-7);
    EXPECT_EQ(back.closed, truth.closed) << file;
  }
  fs::remove_all(dir);
}

}  // namespace

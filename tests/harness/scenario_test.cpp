// Scenario files: every suite scenario loads; mistakes are reported with file, line and field,
// and `limo run` exits 2 on them; pass criteria are checked as written.
#include "harness/scenario.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "harness/run_metrics.hpp"
#include "limo/presets.hpp"

namespace fs = std::filesystem;
namespace h = limo::sim::harness;
using limo::sim::config::ConfigError;

namespace {

const fs::path kRepo = LIMO_SOURCE_DIR;

/// A scratch folder with one scenario file.
class ScenarioFile : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("limo_scenario_test_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path write(const std::string& text, const std::string& name = "s.yaml") {
    std::ofstream(dir_ / name) << text;
    return dir_ / name;
  }
  /// The ConfigError load_scenario throws (fails the test if none).
  ConfigError error_of(const fs::path& file, std::vector<std::string> sets = {}) {
    try {
      h::load_scenario(file, sets);
    } catch (const ConfigError& e) {
      return e;
    }
    ADD_FAILURE() << "no error for " << file;
    return ConfigError("", 0, 0, "", "");
  }
  fs::path dir_;
};

TEST(SuiteScenarios, EveryFileLoadsAndHasCriteria) {
  int files = 0;
  for (const auto& entry : fs::directory_iterator(kRepo / "scenarios")) {
    if (entry.path().extension() != ".yaml") continue;
    SCOPED_TRACE(entry.path().string());
    const h::Scenario s = h::load_scenario(entry.path());
    EXPECT_EQ(s.name, entry.path().stem().string()) << "name must match the file name";
    EXPECT_FALSE(s.criteria.empty());
    ++files;
  }
  EXPECT_GE(files, 16);
}

TEST(SuiteScenarios, EveryCircuitScenarioFailsWhenTheCarLeavesTheTrack) {
  // Runs on a circuit (a generated trackdrive layout or a track file) must keep the true car
  // inside the boundaries: a criterion track_limits.crossings_gt <= 0. (Not the skidpad: its
  // generated boundaries are offsets of a figure-eight centreline the car crosses by design.)
  int circuits = 0;
  for (const auto& entry : fs::directory_iterator(kRepo / "scenarios")) {
    if (entry.path().extension() != ".yaml") continue;
    const auto s = h::load_scenario(entry.path());
    if (s.track.source != h::TrackSource::kTrackdrive && s.track.source != h::TrackSource::kFile) {
      continue;
    }
    ++circuits;
    const bool guarded = std::any_of(s.criteria.begin(), s.criteria.end(), [](const auto& c) {
      return c.metric == "track_limits.crossings_gt" && c.max && *c.max == 0.0;
    });
    // Or it leaves the track by design (track_limits_excursion.yaml), and says so: the
    // crossings must happen, and each must be detected.
    const auto has = [&](const char* metric, auto test) {
      return std::any_of(s.criteria.begin(), s.criteria.end(),
                         [&](const auto& c) { return c.metric == metric && test(c); });
    };
    const bool on_purpose =
        has("track_limits.crossings_gt", [](const auto& c) { return c.min && *c.min >= 1.0; }) &&
        has("track_limits.crossings_missed", [](const auto& c) { return c.max && *c.max == 0.0; });
    EXPECT_TRUE(guarded || on_purpose)
        << entry.path()
        << " has no {metric: track_limits.crossings_gt, max: 0} (nor, leaving the track on "
           "purpose, crossings_gt min >= 1 and crossings_missed max 0)";
  }
  EXPECT_GE(circuits, 13);
}

TEST_F(ScenarioFile, DefaultsFillWhatTheFileLeavesOut) {
  const h::Scenario s = h::load_scenario(write("name: x\nduration: 5\n"));
  EXPECT_EQ(s.name, "x");
  EXPECT_DOUBLE_EQ(s.duration, 5.0);
  EXPECT_EQ(s.sensors.lidar.name, "HDL-32E");
  EXPECT_EQ(s.core.localizer.num_neighbours, limo::LocalizerParams{}.num_neighbours);
}

TEST_F(ScenarioFile, UnknownKeyNamesFileAndLine) {
  const fs::path f = write("name: x\nsensors:\n  lidar:\n    modle: VLP-16\n");
  const ConfigError e = error_of(f);
  EXPECT_EQ(e.source(), f.string());
  EXPECT_EQ(e.line(), 4);
  EXPECT_NE(std::string(e.what()).find("modle"), std::string::npos) << e.what();
}

TEST_F(ScenarioFile, WrongTypeNamesFileAndLine) {
  const ConfigError e = error_of(write("name: x\nduration: fast\n"));
  EXPECT_EQ(e.line(), 2);
  EXPECT_EQ(e.field(), "duration");
}

TEST_F(ScenarioFile, OutOfRangeNamesFileAndLine) {
  const ConfigError e = error_of(write("name: x\nfaults:\n  lidar_keep_every: 0\n"));
  EXPECT_EQ(e.line(), 3);
  EXPECT_EQ(e.field(), "faults.lidar_keep_every");
}

TEST_F(ScenarioFile, UnknownLidarModelIsRejected) {
  const ConfigError e = error_of(write("name: x\nsensors: {lidar: {model: VLP-17}}\n"));
  EXPECT_EQ(e.line(), 2);
  EXPECT_EQ(e.field(), "sensors.lidar.model");
}

TEST_F(ScenarioFile, MissingTrackFileNamesFileAndLine) {
  const ConfigError e =
      error_of(write("name: x\ntrack:\n  source: file\n  file: nowhere/track.yaml\n"));
  EXPECT_EQ(e.line(), 4);
  EXPECT_EQ(e.field(), "track.file");
  EXPECT_NE(std::string(e.what()).find("not found"), std::string::npos) << e.what();
}

TEST_F(ScenarioFile, TrackPathResolvesAgainstTheScenarioFile) {
  fs::copy_file(kRepo / "scenes/tracks/fssim_FSG.yaml", dir_ / "fsg.yaml");
  fs::create_directories(dir_ / "sub");
  const h::Scenario s =
      h::load_scenario(write("name: x\ntrack: {source: file, file: ../fsg.yaml}\n", "sub/s.yaml"));
  EXPECT_TRUE(fs::equivalent(s.track.file, dir_ / "fsg.yaml"));
}

TEST_F(ScenarioFile, UnknownCriterionMetricIsRejected) {
  const ConfigError e = error_of(write("name: x\ncriteria:\n  - {metric: error.ate_m, max: 1}\n"));
  EXPECT_EQ(e.line(), 3);
}

TEST_F(ScenarioFile, CriterionWithMinAboveMaxIsRejectedAtLoad) {
  // No value can meet it: found when the file is loaded, not at the end of the run.
  const ConfigError e =
      error_of(write("name: x\ncriteria:\n  - {metric: error.ate_rmse_m, max: 0.5}\n"
                     "  - {metric: gt.peak_speed_mps, min: 20, max: 10}\n"));
  EXPECT_EQ(e.line(), 4) << e.what();
  EXPECT_EQ(e.field().rfind("criteria.1", 0), 0u) << e.what();
  EXPECT_NE(e.detail().find("min"), std::string::npos) << e.what();
  // Equal bounds are a valid (exact) criterion.
  EXPECT_NO_THROW(
      h::load_scenario(write("name: x\ncriteria: [{metric: map.points, min: 3, max: 3}]\n")));
}

TEST_F(ScenarioFile, HoldShorterThanCoreStartUpIsRejected) {
  error_of(write("name: x\nstart: {hold: 0.2}\n"));
}

TEST_F(ScenarioFile, SetOverridesAndBadSetIsRejected) {
  const fs::path f = write("name: x\n");
  const h::Scenario s =
      h::load_scenario(f, std::vector<std::string>{"faults.lidar_keep_every=64"}, 7);
  EXPECT_EQ(s.faults.lidar_keep_every, 64);
  EXPECT_EQ(s.seed, 7u);
  const ConfigError unknown = error_of(f, {"faults.keep_every=64"});
  EXPECT_NE(std::string(unknown.what()).find("keep_every"), std::string::npos);
  const ConfigError range = error_of(f, {"faults.lidar_keep_every=1000"});
  EXPECT_EQ(range.field(), "faults.lidar_keep_every");
  error_of(f, {"duration"});  // no '='
}

TEST_F(ScenarioFile, TimeOffsetKeysBindAndOutOfRangeNamesTheField) {
  const h::Scenario s = h::load_scenario(
      write("name: x\nfaults: {lidar_time_offset: 0.005, lidar_clock_drift_ppm: 50}\n"
            "core: {localizer: {estimate_time_offset: true, init_time_offset_std: 0.01,\n"
            "                   time_offset_random_walk: 3e-4}}\n"));
  EXPECT_DOUBLE_EQ(s.faults.lidar_time_offset, 0.005);
  EXPECT_DOUBLE_EQ(s.faults.lidar_clock_drift_ppm, 50.0);
  EXPECT_TRUE(s.core.localizer.estimate_time_offset);
  EXPECT_DOUBLE_EQ(s.core.localizer.init_time_offset_std, 0.01);
  EXPECT_DOUBLE_EQ(s.core.localizer.time_offset_random_walk, 3e-4);
  const ConfigError drift = error_of(write("name: x\nfaults:\n  lidar_clock_drift_ppm: 2000\n"));
  EXPECT_EQ(drift.line(), 3);
  EXPECT_EQ(drift.field(), "faults.lidar_clock_drift_ppm");
  const ConfigError prior =
      error_of(write("name: x\ncore:\n  localizer:\n    init_time_offset_std: 0\n"));
  EXPECT_EQ(prior.line(), 4);
  EXPECT_EQ(prior.field(), "core.localizer.init_time_offset_std");
}

TEST_F(ScenarioFile, DumpLoadsBackToTheSameScenario) {
  const h::Scenario a = h::load_scenario(kRepo / "scenarios/aggressive.yaml");
  const fs::path f = write(h::dump_scenario(a));
  const h::Scenario b = h::load_scenario(f);
  EXPECT_EQ(h::dump_scenario(a), h::dump_scenario(b));
}

// --- the resolved run setup --------------------------------------------------------------------

TEST_F(ScenarioFile, LidarModelKeyLoadsTheTableAndTheOtherKeysOverrideIt) {
  const h::Scenario s = h::load_scenario(
      write("name: x\nsensors: {lidar: {model: VLP-16, max_range: 50, rotation_rate: 20}}\n"));
  const limo::sim::sensors::LidarModel table = limo::sim::sensors::lidar_model("VLP-16");
  EXPECT_EQ(s.sensors.lidar.name, "VLP-16");
  EXPECT_EQ(s.sensors.lidar.vertical_angle, table.vertical_angle);
  EXPECT_EQ(s.sensors.lidar.firing_offset, table.firing_offset);
  EXPECT_EQ(s.sensors.lidar.columns, table.columns);
  EXPECT_DOUBLE_EQ(s.sensors.lidar.range_noise_sigma, table.range_noise_sigma);
  EXPECT_DOUBLE_EQ(s.sensors.lidar.max_range, 50.0);
  EXPECT_DOUBLE_EQ(s.sensors.lidar.rotation_rate, 20.0);
  // --set picks another table: its fields replace the file's overrides.
  const h::Scenario t = h::load_scenario(write("name: x\nsensors: {lidar: {max_range: 50}}\n"),
                                         std::vector<std::string>{"sensors.lidar.model=OS1-64"});
  const limo::sim::sensors::LidarModel os1 = limo::sim::sensors::lidar_model("OS1-64");
  EXPECT_EQ(t.sensors.lidar.beams(), os1.beams());
  EXPECT_DOUBLE_EQ(t.sensors.lidar.max_range, os1.max_range);
}

TEST_F(ScenarioFile, DumpOfEveryLidarModelLoadsBackUnchanged) {
  for (const char* model : {"VLP-16", "HDL-32E", "HDL-64E", "OS1-64", "OS1-128-2048x10"}) {
    SCOPED_TRACE(model);
    const h::Scenario a = h::load_scenario(
        write("name: x\n"), std::vector<std::string>{std::string("sensors.lidar.model=") + model,
                                                     "sensors.lidar.max_range=60"});
    const h::Scenario b = h::load_scenario(write(h::dump_scenario(a), "dump.yaml"));
    EXPECT_EQ(h::dump_scenario(a), h::dump_scenario(b));
    EXPECT_EQ(b.sensors.lidar.vertical_angle, a.sensors.lidar.vertical_angle);
    EXPECT_EQ(b.sensors.lidar.columns, a.sensors.lidar.columns);
  }
}

TEST_F(ScenarioFile, ResolveSeedsEverySensorAndGivesTheFaultsTheSweepTiming) {
  const h::RunSetup r =
      h::load_run_setup(write("name: x\nseed: 9\nmode: realtime\nsensors: {lidar: {model: HDL-32E, "
                              "rotation_rate: 20, columns: 900}}\n"));
  EXPECT_EQ(r.scenario.sensors.imu.seed, 9u);
  EXPECT_DOUBLE_EQ(r.scenario.faults.sweep_period, 0.05);
  EXPECT_DOUBLE_EQ(r.scenario.faults.sweep_phase, r.scenario.sensors.lidar.phase);
  EXPECT_TRUE(r.scenario.core.odometry.realtime);
  const h::RunSetup other = h::load_run_setup(write("name: x\nseed: 10\n"));
  EXPECT_NE(other.scenario.sensors.lidar_sim.seed, r.scenario.sensors.lidar_sim.seed);
  EXPECT_FALSE(other.scenario.core.odometry.realtime);
  EXPECT_FALSE(other.track.cones.empty()) << "the default acceleration layout";
}

TEST_F(ScenarioFile, RoadVibrationAndIsolatorKeysBindOntoTheWorldStructs) {
  const h::RunSetup r = h::load_run_setup(
      write("name: x\nseed: 4\nroad: {class: C, kerbs: true, resolution: 0.1, "
            "kerb: {height: 0.05}}\ncar:\n  tyre_vertical_stiffness: 120000\n"
            "  imu_isolator: {enabled: true, natural_frequency: 30, damping_ratio: 0.2}\n"
            "  drivetrain_vibration: {enabled: true, gear_ratio: 11.5, "
            "rotor_harmonics: [[2, 0.1]]}\n"));
  const limo::sim::world::RoadOptions& road = r.scenario.world.scene.road;
  EXPECT_EQ(road.road_class, limo::sim::world::RoadClass::kC);
  EXPECT_TRUE(road.kerbs);
  EXPECT_DOUBLE_EQ(road.resolution, 0.1);
  EXPECT_DOUBLE_EQ(road.kerb.height, 0.05);
  const limo::sim::world::CarParams& car = r.scenario.world.car;
  EXPECT_DOUBLE_EQ(car.tyre_vertical_stiffness, 120000);
  EXPECT_TRUE(car.imu_isolator.enabled);
  EXPECT_DOUBLE_EQ(car.imu_isolator.natural_frequency, 30);
  EXPECT_DOUBLE_EQ(car.imu_isolator.damping_ratio, 0.2);
  EXPECT_TRUE(car.drivetrain_vibration.enabled);
  EXPECT_DOUBLE_EQ(car.drivetrain_vibration.gear_ratio, 11.5);
  ASSERT_EQ(car.drivetrain_vibration.rotor_harmonics.size(), 1u);
  // The road's seed derives from the scenario seed when the file leaves it unset: the same
  // seed gives the same road, another seed another; an explicit seed is kept.
  ASSERT_TRUE(road.seed.has_value());
  const h::RunSetup same = h::load_run_setup(write("name: x\nseed: 4\nroad: {class: C}\n"));
  const h::RunSetup other = h::load_run_setup(write("name: x\nseed: 5\nroad: {class: C}\n"));
  const h::RunSetup fixed =
      h::load_run_setup(write("name: x\nseed: 5\nroad: {class: C, seed: 77}\n"));
  EXPECT_EQ(same.scenario.world.scene.road.seed, road.seed);
  EXPECT_NE(other.scenario.world.scene.road.seed, road.seed);
  EXPECT_EQ(fixed.scenario.world.scene.road.seed, std::optional<std::uint64_t>(77));
  // The defaults are today's ideal world, and then no seed is made up.
  const h::RunSetup plain = h::load_run_setup(write("name: x\n"));
  EXPECT_FALSE(plain.scenario.world.scene.road.modelled());
  EXPECT_FALSE(plain.scenario.world.scene.road.seed.has_value());
  EXPECT_FALSE(plain.scenario.world.car.imu_isolator.enabled);
  EXPECT_FALSE(plain.scenario.world.car.drivetrain_vibration.enabled);
}

TEST_F(ScenarioFile, RealismProfilesLoadTheirTableAndExplicitKeysOverrideIt) {
  namespace w = limo::sim::world;
  // ideal is today's world: the defaults, exactly.
  const h::RunSetup plain = h::load_run_setup(write("name: x\n"));
  const h::RunSetup ideal = h::load_run_setup(write("name: x\nrealism: ideal\n"));
  EXPECT_EQ(plain.scenario.realism, "ideal");
  EXPECT_EQ(h::dump_scenario(ideal.scenario), h::dump_scenario(plain.scenario));
  // datasheet: class A, the unbalance on, the IMU isolated, the MTi-630, the LiDAR effects.
  const h::RunSetup ds = h::load_run_setup(write("name: x\nrealism: datasheet\n"));
  const h::Scenario& d = ds.scenario;
  EXPECT_EQ(d.world.scene.road.road_class, w::RoadClass::kA);
  EXPECT_TRUE(d.world.car.drivetrain_vibration.enabled);
  EXPECT_DOUBLE_EQ(d.world.car.drivetrain_vibration.rotor_balance_grade, 2.5);
  EXPECT_TRUE(d.world.car.imu_isolator.enabled);
  EXPECT_EQ(d.sensors.imu.profile, "mti-630");
  EXPECT_EQ(d.sensors.imu.noise.accelerometer_noise_density,
            limo::sim::sensors::imu_profile("mti-630").config.noise.accelerometer_noise_density);
  EXPECT_EQ(d.sensors.lidar_sim.effects.footprint_rays, 7);
  EXPECT_TRUE(d.sensors.lidar_sim.effects.detection_threshold);
  EXPECT_TRUE(d.sensors.lidar_sim.effects.footprint_range_noise);
  // harsh: class C, G 6.3 rotors, the IMU bolted on, the BMI270.
  const h::Scenario hs = h::load_run_setup(write("name: x\nrealism: harsh\n")).scenario;
  EXPECT_EQ(hs.world.scene.road.road_class, w::RoadClass::kC);
  EXPECT_DOUBLE_EQ(hs.world.car.drivetrain_vibration.rotor_balance_grade, 6.3);
  EXPECT_FALSE(hs.world.car.imu_isolator.enabled);
  EXPECT_EQ(hs.sensors.imu.profile, "bmi270");
  // Any key of the file overrides the profile, wherever it stands in the file.
  const h::Scenario o = h::load_run_setup(write("name: x\nroad: {class: B}\nrealism: datasheet\n"
                                                "sensors: {imu: {profile: bmi270}, "
                                                "lidar_effects: {footprint_rays: 19}}\n"
                                                "car: {imu_isolator: {enabled: false}}\n"))
                            .scenario;
  EXPECT_EQ(o.world.scene.road.road_class, w::RoadClass::kB);
  EXPECT_EQ(o.sensors.imu.profile, "bmi270");
  EXPECT_EQ(o.sensors.lidar_sim.effects.footprint_rays, 19);
  EXPECT_TRUE(o.sensors.lidar_sim.effects.detection_threshold);  // still the profile's
  EXPECT_FALSE(o.world.car.imu_isolator.enabled);
  EXPECT_TRUE(o.world.car.drivetrain_vibration.enabled);
  // --set realism=ideal takes a datasheet file back to today's world.
  const h::Scenario back = h::load_run_setup(write("name: x\nrealism: datasheet\n"),
                                             std::vector<std::string>{"realism=ideal"})
                               .scenario;
  EXPECT_EQ(h::dump_scenario(back), h::dump_scenario(plain.scenario));
  // The dump round-trips: it names the profile and every value.
  const fs::path dumped = write(h::dump_scenario(d), "dumped.yaml");
  EXPECT_EQ(h::dump_scenario(h::load_run_setup(dumped).scenario), h::dump_scenario(d));
}

TEST_F(ScenarioFile, BadRealismAndUnknownWorldKeysNameTheField) {
  const fs::path f = write("name: x\n", "plain.yaml");
  const ConfigError bad = error_of(write("name: x\nrealism: real\n"));
  EXPECT_EQ(bad.field(), "realism");
  EXPECT_NE(std::string(bad.what()).find("datasheet"), std::string::npos) << bad.what();
  EXPECT_EQ(error_of(f, {"realism=5"}).field(), "realism");
  EXPECT_EQ(error_of(write("name: x\nroad: {clas: A}\n")).field(), "road.clas");
  EXPECT_EQ(error_of(f, {"car.drivetrain_vibration.grade=3"}).field(),
            "car.drivetrain_vibration.grade");
  EXPECT_EQ(error_of(write("name: x\ncar: {imu_isolator: {stiffness: 3}}\n")).field(),
            "car.imu_isolator.stiffness");
  EXPECT_EQ(error_of(f, {"car.drivetrain_vibration.rotor_mass=-1"}).field(),
            "car.drivetrain_vibration.rotor_mass");
  EXPECT_EQ(error_of(f, {"car.imu_isolator.damping_ratio=abc"}).field(),
            "car.imu_isolator.damping_ratio");
  EXPECT_EQ(error_of(f, {"sensors.lidar_effects.footprint_plane_tolerance=0"}).field(),
            "sensors.lidar_effects.footprint_plane_tolerance");
}

TEST_F(ScenarioFile, BadRoadInputNamesTheField) {
  const fs::path f = write("name: x\n");
  const ConfigError cls = error_of(f, {"road.class=Z"});
  EXPECT_EQ(cls.field(), "road.class");
  EXPECT_NE(std::string(cls.what()).find("smooth"), std::string::npos) << cls.what();
  const ConfigError res = error_of(f, {"road.resolution=-0.05"});
  EXPECT_EQ(res.field(), "road.resolution");
  const ConfigError iso = error_of(f, {"car.imu_isolator.natural_frequency=0"});
  EXPECT_EQ(iso.field(), "car.imu_isolator.natural_frequency");
  const ConfigError taper = error_of(f, {"road.class=A", "road.taper=20"});
  EXPECT_NE(std::string(taper.what()).find("taper"), std::string::npos) << taper.what();
  // A grid too large for the track is reported against the scenario's road section.
  try {
    h::load_run_setup(f, std::vector<std::string>{"road.class=A", "road.resolution=0.004"});
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "road");
    EXPECT_NE(std::string(e.what()).find("resolution"), std::string::npos) << e.what();
  }
}

TEST_F(ScenarioFile, CoreSensorsPerturbTheTrueMountAsTheExtrinsicErrorSays) {
  const h::RunSetup r = h::load_run_setup(
      write("name: x\nextrinsic_error: {rotation_deg: 5, axis: [0, 0, 2], translation: 0.1, "
            "direction: [0, 3, 4]}\n"));
  Eigen::Isometry3d T_true = Eigen::Isometry3d::Identity();
  T_true.linear() = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX()).toRotationMatrix();
  T_true.translation() = Eigen::Vector3d(0.9, 0.0, -0.05);
  const limo::SensorSetup s = r.core_sensors(T_true);
  EXPECT_DOUBLE_EQ(s.lidar_sweep_period, 0.1);
  // Closed form: R_prior = Rz(5 deg) R_true, p_prior = p_true + 0.1 (0, 0.6, 0.8).
  const Eigen::Matrix3d R_expected =
      Eigen::AngleAxisd(5.0 * M_PI / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix() *
      T_true.linear();
  const Eigen::Matrix3d R_prior =
      Eigen::AngleAxisd(s.rotvec_imu_lidar.norm(), s.rotvec_imu_lidar.normalized())
          .toRotationMatrix();
  EXPECT_LT((R_prior - R_expected).norm(), 1e-12);
  EXPECT_LT((s.p_imu_lidar - Eigen::Vector3d(0.9, 0.06, 0.03)).norm(), 1e-12);
}

TEST_F(ScenarioFile, ResolveReportsAModuleCheckAgainstTheScenario) {
  // 20 Hz with the VLP-16's 1800 columns leaves no time for its 16 firings per column.
  const fs::path f = write("name: x\nsensors: {lidar: {model: VLP-16, rotation_rate: 20}}\n");
  try {
    h::load_run_setup(f);
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.source(), f.string());
    EXPECT_EQ(e.field(), "sensors.lidar");
    EXPECT_NE(std::string(e.what()).find("firing_offset"), std::string::npos) << e.what();
  }
}

TEST_F(ScenarioFile, AnInconsistentLidarModelIsReportedAgainstTheScenario) {
  // Each key is in range on its own; together they are not.
  const fs::path f = write("name: x\nsensors: {lidar: {min_range: 30, max_range: 20}}\n");
  try {
    h::load_run_setup(f);
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.source(), f.string());
    EXPECT_EQ(e.field(), "sensors.lidar");
  }
}

TEST_F(ScenarioFile, CorePresetLoadsItsConfigurationAndTheOtherKeysOverrideIt) {
  const h::Scenario s = h::load_scenario(
      write("name: x\ncore: {preset: fastlio2, localizer: {max_iterations: 6}}\n"));
  const limo::Params f = limo::preset_params("fastlio2");
  EXPECT_EQ(s.core.preset, "fastlio2");
  EXPECT_TRUE(s.core.odometry.slice_per_rotation);
  EXPECT_EQ(s.core.mapper.voxel, f.mapper.voxel);
  EXPECT_EQ(s.core.localizer.max_iterations, 6);
  const h::Scenario back = h::load_scenario(write(h::dump_scenario(s), "dump.yaml"));
  EXPECT_EQ(h::dump_scenario(back), h::dump_scenario(s));
  // --set core.preset=... (what `limo compare` does) and a bad name.
  const h::Scenario t =
      h::load_scenario(write("name: x\n"), std::vector<std::string>{"core.preset=fastlio2"});
  EXPECT_EQ(t.core.localizer.rematch, limo::Rematch::kAfterConvergence);
  const ConfigError e = error_of(write("name: x\ncore: {preset: fast-lio}\n"));
  EXPECT_EQ(e.field(), "core.preset");
  EXPECT_EQ(e.line(), 2);
}

TEST_F(ScenarioFile, MapBackendIsBoundAndAnUnknownOneNamesTheField) {
  const h::Scenario s = h::load_scenario(
      write("name: x\ncore: {mapper: {backend: voxel_hash, hash_search_rings: 2}}\n"));
  EXPECT_EQ(s.core.mapper.backend, limo::MapBackend::kVoxelHash);
  EXPECT_EQ(s.core.mapper.hash_search_rings, 2);
  EXPECT_EQ(h::load_scenario(write("name: x\n")).core.mapper.backend, limo::MapBackend::kIkdTree);
  const ConfigError e = error_of(write("name: x\ncore:\n  mapper: {backend: octree}\n"));
  EXPECT_EQ(e.field(), "core.mapper.backend");
  EXPECT_EQ(e.line(), 3);
  const ConfigError r = error_of(write("name: x\n"), {"core.mapper.hash_search_rings=5"});
  EXPECT_EQ(r.field(), "core.mapper.hash_search_rings");
}

TEST_F(ScenarioFile, MapVoxelKeepIsBoundAndAnUnknownRuleNamesTheField) {
  EXPECT_EQ(h::load_scenario(write("name: x\n")).core.mapper.voxel_keep, limo::VoxelKeep::kFirst);
  const h::Scenario s =
      h::load_scenario(write("name: x\ncore: {mapper: {voxel_keep: nearest_centre}}\n"));
  EXPECT_EQ(s.core.mapper.voxel_keep, limo::VoxelKeep::kNearestCentre);
  const ConfigError e = error_of(write("name: x\ncore:\n  mapper: {voxel_keep: centroid}\n"));
  EXPECT_EQ(e.field(), "core.mapper.voxel_keep");
  EXPECT_EQ(e.line(), 3);
}

// --- limo run's exit codes on bad input --------------------------------------------------------

/// Exit status of `limo run ARGS`, stderr captured into `err`.
int run_limo(const std::string& args, std::string& err, const fs::path& dir) {
  const fs::path log = dir / "stderr.txt";
  const std::string cmd = std::string(LIMO_BIN) + " run " + args + " --quiet --out " +
                          (dir / "out").string() + " 2> " + log.string() + " > /dev/null";
  const int status = std::system(cmd.c_str());
  std::ifstream in(log);
  err.assign(std::istreambuf_iterator<char>(in), {});
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST_F(ScenarioFile, LimoRunExitsTwoOnBadFilesNamingFileAndLine) {
  struct Case {
    std::string yaml, expect;
  };
  const Case cases[] = {
      {"name: x\ncar:\n  masss: 3\n", "s.yaml:3"},                     // unknown key
      {"name: x\nseed: [1, 2]\n", "s.yaml:2"},                         // wrong type
      {"name: x\nduration: -1\n", "s.yaml:2"},                         // out of range
      {"name: x\ntrack: {source: file, file: no.csv}\n", "s.yaml:2"},  // missing track
      {"name: x\nsensors: {lidar: {model: [1}}\n", "s.yaml"},          // malformed YAML
      {"name: x\nduration: 1\ncriteria: [{metric: map.points, min: 2, max: 1}]\n",
       "s.yaml:3"},  // a criterion no value meets
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.yaml);
    std::string err;
    EXPECT_EQ(run_limo(write(c.yaml).string(), err, dir_), 2);
    EXPECT_NE(err.find(c.expect), std::string::npos) << err;
  }
  std::string err;
  EXPECT_EQ(run_limo(write("name: x\n").string() + " --set sensors.lidar.rate=3", err, dir_), 2);
  EXPECT_NE(err.find("sensors.lidar.rate"), std::string::npos) << err;
  EXPECT_EQ(run_limo((dir_ / "absent.yaml").string(), err, dir_), 2);
  EXPECT_NE(err.find("absent.yaml"), std::string::npos) << err;
}

// --- pass criteria ------------------------------------------------------------------------------

TEST(Criteria, MaxAndMinAreCheckedAndMissingValuesFail) {
  const h::Json m = {{"error", {{"ate_rmse_m", 0.2}, {"max_pos_err_m", nullptr}}},
                     {"gt", {{"peak_speed_mps", 21.0}}}};
  EXPECT_DOUBLE_EQ(h::metric_at(m, "error.ate_rmse_m"), 0.2);
  EXPECT_TRUE(std::isnan(h::metric_at(m, "error.max_pos_err_m")));
  EXPECT_TRUE(std::isnan(h::metric_at(m, "error.nothing")));
  std::vector<h::Criterion> c(1);
  c[0] = {"error.ate_rmse_m", 0.25, std::nullopt};
  EXPECT_TRUE(h::check_criteria(c, m).empty());
  c[0] = {"error.ate_rmse_m", 0.15, std::nullopt};
  EXPECT_EQ(h::check_criteria(c, m).size(), 1u);
  c[0] = {"gt.peak_speed_mps", std::nullopt, 20.0};
  EXPECT_TRUE(h::check_criteria(c, m).empty());
  c[0] = {"gt.peak_speed_mps", std::nullopt, 22.0};
  EXPECT_EQ(h::check_criteria(c, m).size(), 1u);
  c[0] = {"error.max_pos_err_m", 1.0, std::nullopt};
  EXPECT_EQ(h::check_criteria(c, m).size(), 1u) << "a metric with no value must fail";
}

}  // namespace

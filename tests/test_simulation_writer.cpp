// HDF5 storage: the RAII wrapper (io/hdf5_file.hpp) and the simulation writer.
#include <gtest/gtest.h>

#include <sys/stat.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "config/study_config.hpp"
#include "io/hdf5_file.hpp"
#include "io/simulation_writer.hpp"
#include "model/biped_params.hpp"
#include "sim/simulation_result.hpp"

namespace bipedmc {
namespace {

namespace fs = std::filesystem;

constexpr double kInf = std::numeric_limits<double>::infinity();

/// A fresh directory per test, removed afterwards.
class SimulationWriterTest : public ::testing::Test {
protected:
  void SetUp() override {
    std::string pattern = (fs::temp_directory_path() / "bipedmc_h5_XXXXXX").string();
    ASSERT_NE(::mkdtemp(pattern.data()), nullptr);
    dir_ = pattern;
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  std::string file(const std::string& name) const { return (dir_ / name).string(); }
  std::vector<std::string> listing() const {
    std::vector<std::string> names;
    for (const auto& entry : fs::directory_iterator(dir_))
      names.push_back(entry.path().filename().string());
    return names;
  }

  fs::path dir_;
};

/// A value with all mantissa bits in use, distinct per (series, row, column).
double value(int series, Eigen::Index row, Eigen::Index col) {
  return std::sin(1.0 + 0.37 * series + 0.0123 * static_cast<double>(row) + 0.71 * static_cast<double>(col)) *
         std::pow(10.0, series % 5 - 2);
}

void fill(Series& s, int series, Eigen::Index rows, Eigen::Index cols) {
  s.resize(rows, cols);
  for (Eigen::Index i = 0; i < rows; ++i)
    for (Eigen::Index j = 0; j < cols; ++j)
      s(i, j) = value(series, i, j);
}

bool same_bits(const double* a, const double* b, std::size_t n) {
  return n == 0 || std::memcmp(a, b, n * sizeof(double)) == 0;
}

const std::string kStudyText = "# Étude: hip sweep — θ₃ ≈ 0 rad, μ ≥ 0.3\n"
                               "[study]\nname = \"unit\"\n\n[controller]\nLambda = [20, 20, 20]\n"
                               "\ttab and \"quotes\" and 日本語\n";

StudyConfig make_study() {
  StudyConfig study;
  study.name = "unit-θ";
  study.source_path = "/some/where/study.toml";
  study.source_text = kStudyText;
  study.perturbation.mode = UncertaintyMode::kPlantVariation;
  study.perturbation.errors.m << 0.1, -0.2, 0.3, -0.4, 0.05;
  study.perturbation.errors.I << -0.1, 0.2, -0.3, 0.4, -0.05;
  study.perturbation.errors.l << 0.01, 0.02, 0.03, 0.04, 0.05;
  study.perturbation.errors.d << -0.01, -0.02, -0.03, -0.04, -0.05;
  study.reference.duration = 0.1;
  study.reference.x_h = {0.29, 0.39, 1.0, 1.1, 0.25, -0.5};
  study.reference.y_h = {0.47, 0.46, 0.01, -0.02, 0.3, 0.4};
  study.reference.theta_3 = {0.01, -0.02, 0.03, -0.04, 0.05, -0.06};
  study.integrator.stepper = "rk4";
  study.integrator.abs_tol = 1e-9;
  study.integrator.rel_tol = 1e-8;
  study.integrator.dt_output = 1e-3;
  study.integrator.dt_fixed = 2e-5;
  study.integrator.max_steps = 123456789012LL;
  study.initial.p_error << 0.001, -0.002, 0.003;
  study.initial.p_dot_error << -0.01, 0.02, -0.03;
  return study;
}

SimulationResult make_result(Eigen::Index n) {
  SimulationResult r;
  r.status = SimStatus::kContactLost;
  r.message = "normal force ≤ 0 at t = 0.05 s\n(front foot)";
  r.true_params = table1_params();
  r.estimate_params = perturbed(r.true_params, make_study().perturbation.errors);
  r.controller.Lambda << 10.0, 20.0, 30.0;
  r.controller.alpha << 123.456, 234.567, 345.678;
  r.controller.sigma << 1.0, 2.0, 3.0;
  r.controller.eta << 11.0, 12.0, 13.0, 14.0, 15.0;
  r.controller.epsilon << 0.011, 0.012, 0.013;
  r.controller.k_min = 0.45;
  r.controller.switching = Switching::kSign;
  r.controller.alpha_from_epsilon = true;
  r.controller.alpha_safety = 1.25;
  r.nu << 0.1, 0.2, 0.3;
  r.t.resize(n);
  for (Eigen::Index i = 0; i < n; ++i)
    r.t(i) = static_cast<double>(i) * 1e-3;
  fill(r.theta, 1, n, 5);
  fill(r.theta_dot, 2, n, 5);
  fill(r.theta_ddot, 3, n, 5);
  fill(r.T, 4, n, 5);
  fill(r.tau, 5, n, 6);
  fill(r.p, 6, n, 3);
  fill(r.p_dot, 7, n, 3);
  fill(r.p_ref, 8, n, 3);
  fill(r.p_dot_ref, 9, n, 3);
  fill(r.e, 10, n, 3);
  fill(r.s, 11, n, 3);
  fill(r.lambda, 12, n, 2);
  fill(r.grf_rear, 13, n, 2);
  fill(r.grf_front, 14, n, 2);
  fill(r.delta_D, 16, n, 5);
  fill(r.C_delta_D, 17, n, 3);
  fill(r.switching_gain, 18, n, 3);
  fill(r.K_diag, 19, n, 3);
  fill(r.K_coupling, 20, n, 3);
  r.mu_required.resize(n);
  for (Eigen::Index i = 0; i < n; ++i)
    r.mu_required(i) = (i % 10 == 7) ? kInf : std::abs(value(15, i, 0));
  r.mu_com_bound.resize(n);
  for (Eigen::Index i = 0; i < n; ++i)
    r.mu_com_bound(i) = (i % 10 == 3) ? kInf : std::abs(value(21, i, 0));
  r.steps = 4242;
  r.rhs_evaluations = 25452;
  r.wall_time = 0.0123;
  return r;
}

struct Expected {
  std::string name;
  const double* data;
  std::vector<hsize_t> shape;
  std::vector<std::string> columns;
  std::string units;
};

std::vector<Expected> expected_trajectory(const SimulationResult& r) {
  const auto n = static_cast<hsize_t>(r.t.size());
  const std::vector<std::string> links(kLinkNames.begin(), kLinkNames.end());
  const std::vector<std::string> actuators(kActuatorNames.begin(), kActuatorNames.end());
  const std::vector<std::string> coords(kCoordNames.begin(), kCoordNames.end());
  const std::vector<std::string> xy{"x", "y"};
  return {
      {"t", r.t.data(), {n}, {}, "s"},
      {"theta", r.theta.data(), {n, 5}, links, "rad"},
      {"theta_dot", r.theta_dot.data(), {n, 5}, links, "rad/s"},
      {"theta_ddot", r.theta_ddot.data(), {n, 5}, links, "rad/s^2"},
      {"T", r.T.data(), {n, 5}, links, "N m"},
      {"tau", r.tau.data(), {n, 6}, actuators, "N m"},
      {"p", r.p.data(), {n, 3}, coords, "m, m, rad"},
      {"p_dot", r.p_dot.data(), {n, 3}, coords, "m/s, m/s, rad/s"},
      {"p_ref", r.p_ref.data(), {n, 3}, coords, "m, m, rad"},
      {"p_dot_ref", r.p_dot_ref.data(), {n, 3}, coords, "m/s, m/s, rad/s"},
      {"e", r.e.data(), {n, 3}, coords, "m, m, rad"},
      {"s", r.s.data(), {n, 3}, coords, "m/s, m/s, rad/s"},
      {"lambda", r.lambda.data(), {n, 2}, xy, "N"},
      {"grf_rear", r.grf_rear.data(), {n, 2}, xy, "N"},
      {"grf_front", r.grf_front.data(), {n, 2}, xy, "N"},
      {"mu_required", r.mu_required.data(), {n}, {}, "1"},
      {"mu_com_bound", r.mu_com_bound.data(), {n}, {}, "1"},
      {"delta_D", r.delta_D.data(), {n, 5}, links, "N m"},
      {"C_delta_D", r.C_delta_D.data(), {n, 3}, coords, "m/s^2, m/s^2, rad/s^2"},
      {"switching_gain", r.switching_gain.data(), {n, 3}, coords, "m/s^2, m/s^2, rad/s^2"},
      {"K_diag", r.K_diag.data(), {n, 3}, coords, "1"},
      {"K_coupling", r.K_coupling.data(), {n, 3}, coords, "m/s^2, m/s^2, rad/s^2"},
  };
}

void expect_dataset(const H5Group& group, const Expected& e) {
  SCOPED_TRACE(group.path() + "/" + e.name);
  H5Dataset dataset = group.open_dataset(e.name);
  const H5Array<double> a = dataset.read_doubles();
  ASSERT_EQ(a.shape, e.shape);
  EXPECT_TRUE(same_bits(a.values.data(), e.data, a.values.size()));
  EXPECT_EQ(dataset.read_string_attribute("units"), e.units);
  if (e.columns.empty()) {
    EXPECT_FALSE(dataset.has_attribute("columns"));
  } else {
    EXPECT_EQ(dataset.read_strings_attribute("columns"), e.columns);
  }
  EXPECT_TRUE(dataset.has_attribute("description"));
}

// ---------------------------------------------------------------------------------------
// write_simulation

TEST_F(SimulationWriterTest, TrajectoryRoundTripsBitForBit) {
  const SimulationResult r = make_result(101);
  const std::string path = file("run.h5");
  write_simulation(path, make_study(), r);

  H5File f = H5File::open(path);
  const H5Group trajectory = f.root().open_group("trajectory");
  const std::vector<Expected> expected = expected_trajectory(r);
  for (const Expected& e : expected)
    expect_dataset(trajectory, e);

  std::vector<std::string> stored;
  for (const Expected& e : expected)
    stored.push_back(e.name);
  std::vector<std::string> actual;
  for (const std::string& name : stored)
    if (trajectory.contains(name)) actual.push_back(name);
  EXPECT_EQ(actual, stored);

  const H5Dataset mu = trajectory.open_dataset("mu_required");
  EXPECT_NE(mu.read_string_attribute("note").find("inf"), std::string::npos);
  const H5Array<double> mu_values = mu.read_doubles();
  EXPECT_EQ(mu_values.values[7], kInf);
  EXPECT_DOUBLE_EQ(trajectory.read_doubles("t").values[100], 0.1);
}

TEST_F(SimulationWriterTest, RootAttributes) {
  const StudyConfig study = make_study();
  const std::string path = file("run.h5");
  write_simulation(path, study, make_result(101));

  H5File f = H5File::open(path);
  const H5Group root = f.root();
  EXPECT_EQ(root.read_string_attribute("tool"), "bipedmc");
  EXPECT_EQ(root.read_string_attribute("version"), BIPEDMC_VERSION);
  EXPECT_EQ(root.read_string_attribute("study_name"), "unit-θ");
  EXPECT_EQ(root.read_string_attribute("study_text"), kStudyText);
  EXPECT_EQ(root.read_string_attribute("study_path"), "/some/where/study.toml");
  EXPECT_EQ(root.read_double_attribute("L"), study.robot.L);
  EXPECT_EQ(root.read_double_attribute("g"), study.robot.g);
  EXPECT_EQ(root.read_string_attribute("status"), to_string(SimStatus::kContactLost));
  EXPECT_EQ(root.read_int_attribute("status_code"), 4);
  EXPECT_EQ(root.read_string_attribute("message"), "normal force ≤ 0 at t = 0.05 s\n(front foot)");
  EXPECT_EQ(root.read_string_attribute("mode"), "plant_variation");
  EXPECT_EQ(root.read_int_attribute("steps"), 4242);
  EXPECT_EQ(root.read_int_attribute("rhs_evaluations"), 25452);
  EXPECT_EQ(root.read_double_attribute("wall_time"), 0.0123);
}

TEST_F(SimulationWriterTest, ParametersAndConfiguration) {
  const StudyConfig study = make_study();
  const SimulationResult r = make_result(101);
  const std::string path = file("run.h5");
  write_simulation(path, study, r);

  H5File f = H5File::open(path);
  const H5Group root = f.root();
  const std::vector<std::string> links(kLinkNames.begin(), kLinkNames.end());
  const std::vector<std::string> coords(kCoordNames.begin(), kCoordNames.end());
  const std::vector<std::string> quintic{"start", "end", "v_start", "v_end", "a_start", "a_end"};

  struct ParamSet {
    const char* group;
    const Vec5 *m, *I, *l, *d;
    std::vector<std::string> units;
  };
  const RelativeErrors& E = study.perturbation.errors;
  const ParamSet sets[] = {
      {"params/true",
       &r.true_params.m,
       &r.true_params.I,
       &r.true_params.l,
       &r.true_params.d,
       {"kg", "kg m^2", "m", "m"}},
      {"params/estimate",
       &r.estimate_params.m,
       &r.estimate_params.I,
       &r.estimate_params.l,
       &r.estimate_params.d,
       {"kg", "kg m^2", "m", "m"}},
      {"params/relative_error", &E.m, &E.I, &E.l, &E.d, {"1", "1", "1", "1"}},
  };
  for (const ParamSet& set : sets) {
    const H5Group g = root.open_group(set.group);
    const Vec5* values[] = {set.m, set.I, set.l, set.d};
    const char* fields[] = {"m", "I", "l", "d"};
    for (int i = 0; i < 4; ++i)
      expect_dataset(g, {fields[i], values[i]->data(), {5}, links, set.units[static_cast<std::size_t>(i)]});
  }

  const H5Group controller = root.open_group("controller");
  const ControllerConfig& c = r.controller;
  expect_dataset(controller, {"Lambda", c.Lambda.data(), {3}, coords, "1/s"});
  expect_dataset(controller, {"alpha", c.alpha.data(), {3}, coords, "s/m, s/m, s/rad"});
  expect_dataset(controller, {"sigma", c.sigma.data(), {3}, coords, "m/s^2, m/s^2, rad/s^2"});
  expect_dataset(controller, {"eta", c.eta.data(), {5}, links, "N m"});
  expect_dataset(controller, {"epsilon", c.epsilon.data(), {3}, coords, "m/s, m/s, rad/s"});
  expect_dataset(controller, {"nu", r.nu.data(), {3}, coords, "1"});
  EXPECT_EQ(controller.read_double_attribute("k_min"), 0.45);
  EXPECT_EQ(controller.read_string_attribute("switching"), "sign");
  EXPECT_EQ(controller.read_int_attribute("alpha_from_epsilon"), 1);
  EXPECT_EQ(controller.read_double_attribute("alpha_safety"), 1.25);

  const H5Group reference = root.open_group("reference");
  EXPECT_EQ(reference.read_double_attribute("duration"), 0.1);
  const double x_h[] = {0.29, 0.39, 1.0, 1.1, 0.25, -0.5};
  const double y_h[] = {0.47, 0.46, 0.01, -0.02, 0.3, 0.4};
  const double theta_3[] = {0.01, -0.02, 0.03, -0.04, 0.05, -0.06};
  expect_dataset(reference, {"x_h", x_h, {6}, quintic, "m, m, m/s, m/s, m/s^2, m/s^2"});
  expect_dataset(reference, {"y_h", y_h, {6}, quintic, "m, m, m/s, m/s, m/s^2, m/s^2"});
  expect_dataset(reference, {"theta_3", theta_3, {6}, quintic, "rad, rad, rad/s, rad/s, rad/s^2, rad/s^2"});

  const H5Group integrator = root.open_group("integrator");
  EXPECT_EQ(integrator.read_string_attribute("stepper"), "rk4");
  EXPECT_EQ(integrator.read_double_attribute("abs_tol"), 1e-9);
  EXPECT_EQ(integrator.read_double_attribute("rel_tol"), 1e-8);
  EXPECT_EQ(integrator.read_double_attribute("dt_output"), 1e-3);
  EXPECT_EQ(integrator.read_double_attribute("dt_fixed"), 2e-5);
  EXPECT_EQ(integrator.read_int_attribute("max_steps"), 123456789012LL);

  const H5Group initial = root.open_group("initial");
  expect_dataset(initial, {"p_error", study.initial.p_error.data(), {3}, coords, "m, m, rad"});
  expect_dataset(initial, {"p_dot_error", study.initial.p_dot_error.data(), {3}, coords, "m/s, m/s, rad/s"});
}

TEST_F(SimulationWriterTest, LeavesNoTemporaryFile) {
  write_simulation(file("run.h5"), make_study(), make_result(101));
  EXPECT_EQ(listing(), std::vector<std::string>{"run.h5"});
}

TEST_F(SimulationWriterTest, ReplacesAnExistingFileOnSuccess) {
  const std::string path = file("run.h5");
  write_simulation(path, make_study(), make_result(101));
  SimulationResult second = make_result(11);
  second.status = SimStatus::kOk;
  write_simulation(path, make_study(), second);
  H5File f = H5File::open(path);
  EXPECT_EQ(f.root().read_string_attribute("status"), to_string(SimStatus::kOk));
  EXPECT_EQ(f.root().read_doubles("trajectory/theta").shape, (std::vector<hsize_t>{11, 5}));
  EXPECT_EQ(listing(), std::vector<std::string>{"run.h5"});
}

TEST_F(SimulationWriterTest, NonExistentDirectoryThrowsWithPathAndLeavesNothing) {
  const std::string path = file("missing/sub/run.h5");
  try {
    write_simulation(path, make_study(), make_result(101));
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(file("missing")));
  EXPECT_TRUE(listing().empty());
}

TEST_F(SimulationWriterTest, FailureKeepsTheExistingFile) {
  const std::string path = file("run.h5");
  write_simulation(path, make_study(), make_result(101));
  const auto size = fs::file_size(path);

  // What an older version or a crash left under FILE.tmp (here a non-empty directory) is neither
  // in the way of the write nor deleted: the temporary name is unique (exec/atomic_file.hpp,
  // whose tests cover a writer failing midway: old file kept, no temporary left).
  fs::create_directories(file("run.h5.tmp/blocker"));
  write_simulation(path, make_study(), make_result(101)); // the same content again
  EXPECT_TRUE(fs::is_directory(file("run.h5.tmp/blocker")));
  fs::remove_all(file("run.h5.tmp"));
  SimulationResult other = make_result(5);

  // A malformed result is refused before any file is touched.
  other.theta.resize(4, 5);
  try {
    write_simulation(path, make_study(), other);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("theta"), std::string::npos) << e.what();
  }
  EXPECT_EQ(listing(), std::vector<std::string>{"run.h5"});
  EXPECT_EQ(fs::file_size(path), size);
  H5File f = H5File::open(path);
  EXPECT_EQ(f.root().read_doubles("trajectory/t").shape, std::vector<hsize_t>{101});
}

TEST_F(SimulationWriterTest, EmptyTrajectory) {
  SimulationResult r; // a run that failed before the first output: everything 0 x 0
  r.status = SimStatus::kUnreachable;
  r.message = "rear leg cannot span the distance";
  const std::string path = file("empty.h5");
  write_simulation(path, make_study(), r);
  H5File f = H5File::open(path);
  const H5Group trajectory = f.root().open_group("trajectory");
  for (const Expected& e : expected_trajectory(r)) {
    SCOPED_TRACE(e.name);
    const H5Array<double> a = trajectory.read_doubles(e.name);
    EXPECT_EQ(a.shape, e.shape);
    EXPECT_EQ(a.shape[0], 0u);
    EXPECT_TRUE(a.values.empty());
  }
  EXPECT_EQ(f.root().read_int_attribute("status_code"), 1);
}

TEST_F(SimulationWriterTest, SameContentGivesSameBytes) {
  write_simulation(file("a.h5"), make_study(), make_result(101));
  write_simulation(file("b.h5"), make_study(), make_result(101));
  std::ifstream a(file("a.h5"), std::ios::binary), b(file("b.h5"), std::ios::binary);
  const std::string bytes_a((std::istreambuf_iterator<char>(a)), std::istreambuf_iterator<char>());
  const std::string bytes_b((std::istreambuf_iterator<char>(b)), std::istreambuf_iterator<char>());
  EXPECT_EQ(bytes_a, bytes_b);
}

// ---------------------------------------------------------------------------------------
// H5File and friends

using H5FileTest = SimulationWriterTest; // same temporary directory fixture

TEST_F(H5FileTest, LargeDatasetIsChunkedCompressedAndExact) {
  const std::string path = file("large.h5");
  const hsize_t rows = 20000, cols = 3;
  std::vector<double> data(rows * cols);
  for (std::size_t i = 0; i < data.size(); ++i)
    data[i] = value(3, static_cast<Eigen::Index>(i), 0);
  {
    H5File f = H5File::create(path);
    H5Group root = f.root();
    root.write_dataset("big", data.data(), rows, cols);
    root.write_dataset("small", data.data(), 10, cols);
  }
  H5File f = H5File::open(path);
  const H5Group root = f.root();
  const H5Array<double> a = root.read_doubles("big");
  ASSERT_EQ(a.shape, (std::vector<hsize_t>{rows, cols}));
  EXPECT_TRUE(same_bits(a.values.data(), data.data(), data.size()));
  EXPECT_EQ(a(123, 2), data[123 * cols + 2]);

  const auto layout = [&](const char* name) {
    const H5Dataset d = root.open_dataset(name);
    const hid_t dcpl = H5Dget_create_plist(d.id());
    const H5D_layout_t l = H5Pget_layout(dcpl);
    const int filters = H5Pget_nfilters(dcpl);
    H5Pclose(dcpl);
    return std::make_pair(l, filters);
  };
  // Shuffle and deflate, then Fletcher-32 (issue #31); a small dataset is one checksummed chunk.
  EXPECT_EQ(layout("big").first, H5D_CHUNKED);
  EXPECT_EQ(layout("big").second, H5Zfilter_avail(H5Z_FILTER_DEFLATE) > 0 ? 3 : 1);
  EXPECT_EQ(layout("small").first, H5D_CHUNKED);
  EXPECT_EQ(layout("small").second, 1);
  EXPECT_TRUE(root.open_dataset("small").has_checksum());
  EXPECT_LT(fs::file_size(path), rows * cols * sizeof(double)); // sin() values compress somewhat
}

TEST_F(H5FileTest, ExtendibleDatasetGrowsByAppendedRows) {
  const std::string path = file("ext.h5");
  std::vector<double> all;
  std::vector<std::int64_t> codes;
  {
    H5File f = H5File::create(path);
    H5Group group = f.root().create_group("campaign/samples");
    H5Dataset d = group.create_extendible_dataset("metrics", 4, 16);
    H5Dataset s = group.create_extendible_dataset("status", 0, 64, H5Type::kInt64);
    EXPECT_EQ(d.shape(), (std::vector<hsize_t>{0, 4}));
    for (int chunk = 0; chunk < 7; ++chunk) {
      const hsize_t n = static_cast<hsize_t>(chunk * 5 + 1);
      std::vector<double> rows(n * 4);
      std::vector<std::int64_t> status(n);
      for (std::size_t i = 0; i < rows.size(); ++i)
        rows[i] = value(chunk, static_cast<Eigen::Index>(i), 1);
      for (std::size_t i = 0; i < n; ++i)
        status[i] = static_cast<std::int64_t>(i % 5) - 1;
      d.append_rows(rows.data(), n, 4);
      s.append_rows(status.data(), n, 1);
      all.insert(all.end(), rows.begin(), rows.end());
      codes.insert(codes.end(), status.begin(), status.end());
      f.flush();
    }
    EXPECT_THROW(d.append_rows(all.data(), 1, 3), std::invalid_argument);
    EXPECT_THROW(s.append_rows(all.data(), 1, 1), std::invalid_argument); // doubles into an int dataset
  }
  H5File f = H5File::open(path);
  const H5Array<double> a = f.root().read_doubles("campaign/samples/metrics");
  ASSERT_EQ(a.shape, (std::vector<hsize_t>{all.size() / 4, 4}));
  EXPECT_TRUE(same_bits(a.values.data(), all.data(), all.size()));
  const H5Array<std::int64_t> c = f.root().read_ints("campaign/samples/status");
  ASSERT_EQ(c.shape, std::vector<hsize_t>{codes.size()});
  EXPECT_EQ(c.values, codes);
}

TEST_F(H5FileTest, AttributesOfEveryKind) {
  const std::string path = file("attrs.h5");
  {
    H5File f = H5File::create(path);
    H5Group root = f.root();
    root.write_string_attribute("s", "first");
    root.write_string_attribute("s", "replaced ✓"); // replacing is allowed
    root.write_string_attribute("empty", "");
    root.write_strings_attribute("names", {"a", "", "ψ\nz"});
    root.write_strings_attribute("no_names", {});
    root.write_int_attribute("i", -(std::int64_t{1} << 40));
    root.write_ints_attribute("is", {1, -2, 3});
    root.write_double_attribute("x", -kInf);
    root.write_doubles_attribute("xs", {0.1, std::nan(""), 1e-300});
    root.write_doubles_attribute("no_xs", {});
  }
  H5File f = H5File::open(path);
  const H5Group root = f.root();
  EXPECT_EQ(root.read_string_attribute("s"), "replaced ✓");
  EXPECT_EQ(root.read_string_attribute("empty"), "");
  EXPECT_EQ(root.read_strings_attribute("names"), (std::vector<std::string>{"a", "", "ψ\nz"}));
  EXPECT_TRUE(root.read_strings_attribute("no_names").empty());
  EXPECT_EQ(root.read_int_attribute("i"), -(std::int64_t{1} << 40));
  EXPECT_EQ(root.read_ints_attribute("is"), (std::vector<std::int64_t>{1, -2, 3}));
  EXPECT_EQ(root.read_double_attribute("x"), -kInf);
  EXPECT_EQ(root.read_double_attribute("i"), -std::pow(2.0, 40)); // numeric conversion on read
  const std::vector<double> xs = root.read_doubles_attribute("xs");
  ASSERT_EQ(xs.size(), 3u);
  EXPECT_TRUE(std::isnan(xs[1]));
  EXPECT_EQ(xs[2], 1e-300);
  EXPECT_TRUE(root.read_doubles_attribute("no_xs").empty());
  EXPECT_TRUE(root.has_attribute("xs"));
  EXPECT_FALSE(root.has_attribute("nope"));
  EXPECT_EQ(root.attribute_names().size(), 9u);
  EXPECT_THROW(root.read_int_attribute("is"), std::runtime_error);   // not a single value
  EXPECT_THROW(root.read_double_attribute("s"), std::runtime_error); // not numeric
  EXPECT_THROW(root.read_string_attribute("x"), std::runtime_error); // not a string
}

TEST_F(H5FileTest, ReadsFixedLengthStrings) {
  const std::string path = file("fixed.h5");
  {
    H5File f = H5File::create(path);
    H5Group root = f.root();
    const hid_t type = H5Tcopy(H5T_C_S1);
    H5Tset_size(type, 4);
    H5Tset_strpad(type, H5T_STR_NULLPAD);
    const hsize_t dims[1] = {2};
    const hid_t space = H5Screate_simple(1, dims, nullptr);
    const hid_t attr = H5Acreate2(root.id(), "fixed", type, space, H5P_DEFAULT, H5P_DEFAULT);
    const char data[8] = {'a', 'b', 'c', 'd', 'x', 'y', '\0', '\0'};
    ASSERT_GE(H5Awrite(attr, type, data), 0);
    H5Aclose(attr);
    H5Sclose(space);
    H5Tclose(type);
  }
  H5File f = H5File::open(path);
  EXPECT_EQ(f.root().read_strings_attribute("fixed"), (std::vector<std::string>{"abcd", "xy"}));
}

// String attributes are written fixed-length (issue #31): their text is in the object header,
// which the 1.10 format checksums, not in the global heap, which has no checksum.  A text too
// long for an object header stays variable-length.
TEST_F(H5FileTest, StringAttributesAreWrittenFixedLengthInTheObjectHeader) {
  const std::string path = file("fixed_written.h5");
  const std::string long_text(60 * 1024, 'x');
  {
    H5File f = H5File::create(path);
    H5Group root = f.root();
    root.write_string_attribute("s", "replaced ✓");
    root.write_strings_attribute("names", {"a", "", "ψ\nz"});
    root.write_strings_attribute("no_names", {});
    root.write_string_attribute("long", long_text);
  }
  H5File f = H5File::open(path);
  const H5Group root = f.root();
  for (const char* name : {"s", "names", "no_names", "long"}) {
    const H5Id attr(H5Aopen(root.id(), name, H5P_DEFAULT), H5Aclose);
    const H5Id type(H5Aget_type(attr.get()), H5Tclose);
    EXPECT_EQ(H5Tget_class(type.get()), H5T_STRING) << name;
    EXPECT_EQ(H5Tis_variable_str(type.get()), std::string(name) == "long" ? 1 : 0) << name;
    EXPECT_EQ(H5Tget_cset(type.get()), H5T_CSET_UTF8) << name;
  }
  EXPECT_EQ(root.read_string_attribute("s"), "replaced ✓");
  EXPECT_EQ(root.read_strings_attribute("names"), (std::vector<std::string>{"a", "", "ψ\nz"}));
  EXPECT_TRUE(root.read_strings_attribute("no_names").empty());
  EXPECT_EQ(root.read_string_attribute("long"), long_text);
}

// Files written before issue #31 hold variable-length string attributes: they still read, and
// a damaged global heap (no checksum) is a refusal naming the attribute, not a crash.
TEST_F(H5FileTest, ReadsVariableLengthStringsAndRefusesADamagedGlobalHeap) {
  const std::string path = file("vlen.h5");
  const std::string text = "a variable-length text of the older files";
  {
    H5File f = H5File::create(path);
    H5Group root = f.root();
    const H5Id type(H5Tcopy(H5T_C_S1), H5Tclose);
    ASSERT_GE(H5Tset_size(type.get(), H5T_VARIABLE), 0);
    ASSERT_GE(H5Tset_cset(type.get(), H5T_CSET_UTF8), 0);
    const H5Id space(H5Screate(H5S_SCALAR), H5Sclose);
    const H5Id attr(H5Acreate2(root.id(), "old", type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT),
                    H5Aclose);
    const char* value = text.c_str();
    ASSERT_GE(H5Awrite(attr.get(), type.get(), &value), 0);
  }
  EXPECT_EQ(H5File::open(path).root().read_string_attribute("old"), text);
  // The global heap collection's object: its size made larger than the collection.
  std::fstream io(path, std::ios::binary | std::ios::in | std::ios::out);
  const std::string bytes((std::istreambuf_iterator<char>(io)), std::istreambuf_iterator<char>());
  const std::size_t at = bytes.find("GCOL");
  ASSERT_NE(at, std::string::npos);
  const std::size_t object_size = at + 16 + 8; // collection header 16 bytes, object's size at 8
  io.seekp(static_cast<std::streamoff>(object_size + 3));
  io.put('\x7f');
  io.close();
  try {
    (void)H5File::open(path).root().read_string_attribute("old");
    ADD_FAILURE() << "a damaged global heap was read";
  } catch (const H5DamageError& e) {
    // Refused when the attribute is read (the heap walked first) or, when reading the metadata
    // kills H5File::open's probe, at the open.
    const std::string what = e.what();
    EXPECT_TRUE(what.find(path + ":/@old': global heap collection") != std::string::npos ||
                what.find("reading its metadata crashes HDF5") != std::string::npos)
        << what;
  }
}

TEST_F(H5FileTest, ErrorsNameTheObject) {
  const std::string path = file("errors.h5");
  H5File f = H5File::create(path);
  {
    H5Group root = f.root();
    root.create_group("g");
    const auto message = [](const auto& call) {
      try {
        call();
      } catch (const std::runtime_error& e) {
        return std::string(e.what());
      }
      return std::string("no exception");
    };
    EXPECT_NE(message([&] { root.open_dataset("g/missing"); }).find(path + ":/g/missing"), std::string::npos);
    EXPECT_NE(message([&] { root.create_group("g"); }).find(path + ":/g"), std::string::npos);
    EXPECT_NE(message([&] { root.read_string_attribute("nope"); }).find("nope"), std::string::npos);
    EXPECT_TRUE(root.contains("g"));
    EXPECT_FALSE(root.contains("g/missing/deeper"));
    EXPECT_FALSE(root.contains("missing"));

    // Closing with objects still open is refused (the file would stay open).
    EXPECT_THROW(f.close(), std::runtime_error);
  }
  f.close();
  EXPECT_THROW(f.root(), std::runtime_error);
  EXPECT_THROW(H5File::create(path), std::runtime_error); // exists: kFailIfExists
  EXPECT_THROW(H5File::open(file("absent.h5")), std::runtime_error);
  std::ofstream(file("garbage.h5")) << "not hdf5";
  EXPECT_THROW(H5File::open(file("garbage.h5")), std::runtime_error);
}

} // namespace
} // namespace bipedmc

/// @file test_h5_file.cpp
/// @brief The HDF5 wrapper (round trips, groups, atomic commit, errors) and the static-result layout.

#include "studies/io/h5_file.hpp"
#include "studies/io/static_output.hpp"

#include <catch2/catch.hpp>

#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <fstream>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <random>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using cisim::h5::Error;
using cisim::h5::Reader;
using cisim::h5::Writer;

namespace {

/// A unique path under the temp directory; removes it (and a leftover temp file) on exit.
struct TempFile {
  std::string path;
  TempFile() {
    static std::atomic<int> counter{0};
    std::random_device random;
    path = (fs::temp_directory_path() /
            ("cisim_test_h5_" + std::to_string(::getpid()) + "_" + std::to_string(counter++) + "_" +
             std::to_string(random()) + ".h5"))
               .string();
  }
  ~TempFile() {
    std::error_code ignored;
    fs::remove(path, ignored);
    fs::remove(temp_of(path), ignored);
  }
  /// The Writer's temporary file for `final_path`.
  static std::string temp_of(const std::string& final_path) {
    return final_path + ".tmp-" + std::to_string(::getpid());
  }
};

/// The dataset's creation layout and filter count, read through the C API.
std::pair<H5D_layout_t, int> layout_of(const std::string& file, const std::string& dataset) {
  cisim::h5::Handle f(H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT));
  cisim::h5::Handle d(H5Dopen2(f.get(), dataset.c_str(), H5P_DEFAULT));
  cisim::h5::Handle p(H5Dget_create_plist(d.get()));
  return {H5Pget_layout(p.get()), H5Pget_nfilters(p.get())};
}

/// Size in bytes of the dataset's stored element type.
std::size_t stored_type_size(const std::string& file, const std::string& dataset) {
  cisim::h5::Handle f(H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT));
  cisim::h5::Handle d(H5Dopen2(f.get(), dataset.c_str(), H5P_DEFAULT));
  cisim::h5::Handle t(H5Dget_type(d.get()));
  return H5Tget_size(t.get());
}

}  // namespace

TEST_CASE("h5: 1-D doubles round trip, NaN included, large ones compressed", "[h5]") {
  TempFile file;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<double> small = {1.5, -2.25, nan, 1e300};
  std::vector<double> large(10000);
  for (std::size_t i = 0; i < large.size(); ++i) large[i] = std::sin(0.01 * static_cast<double>(i));
  {
    Writer w = Writer::create(file.path);
    w.write("/small", small, "mm");
    w.write("large", large, "1");
    w.write("/empty", std::vector<double>{}, "1");
    w.commit();
  }
  Reader r(file.path);
  const auto got = r.read("/small");
  REQUIRE(got.size() == 4);
  CHECK(got[0] == 1.5);
  CHECK(got[1] == -2.25);
  CHECK(std::isnan(got[2]));
  CHECK(got[3] == 1e300);
  CHECK(r.shape("/small") == std::vector<std::size_t>{4});
  CHECK(r.read("/large") == large);
  CHECK(r.read("/empty").empty());
  CHECK(r.shape("/empty") == std::vector<std::size_t>{0});
  CHECK(r.read_string_attribute("/small", "units") == "mm");
  CHECK(r.read_string_attribute("/large", "units") == "1");

  CHECK(layout_of(file.path, "/small") == std::pair<H5D_layout_t, int>{H5D_CONTIGUOUS, 0});
  CHECK(layout_of(file.path, "/large") == std::pair<H5D_layout_t, int>{H5D_CHUNKED, 2});
}

TEST_CASE("h5: 2-D matrix round trip in C order", "[h5]") {
  TempFile file;
  const std::vector<double> m = {1, 2, 3, 4, 5, 6};  // 2 rows x 3 cols
  std::vector<double> big(600 * 4);
  for (std::size_t i = 0; i < big.size(); ++i) big[i] = static_cast<double>(i) * 0.5;
  {
    Writer w = Writer::create(file.path);
    w.write_matrix("/m", m.data(), 2, 3, "N");
    w.write_matrix("/big", big.data(), 600, 4, "mm");
    w.commit();
  }
  Reader r(file.path);
  CHECK(r.shape("/m") == std::vector<std::size_t>{2, 3});
  CHECK(r.read("/m") == m);
  CHECK(r.shape("/big") == std::vector<std::size_t>{600, 4});
  CHECK(r.read("/big") == big);
  CHECK(layout_of(file.path, "/big").first == H5D_CHUNKED);
}

TEST_CASE("h5: int datasets are stored as int32", "[h5]") {
  TempFile file;
  const std::vector<int> v = {0, -1, 7, 2147483647, -2147483647 - 1};
  {
    Writer w = Writer::create(file.path);
    w.write("/ints", v, "1");
    w.commit();
  }
  Reader r(file.path);
  CHECK(r.read_int("/ints") == v);
  CHECK(r.read("/ints") == std::vector<double>{0, -1, 7, 2147483647.0, -2147483648.0});
  CHECK(stored_type_size(file.path, "/ints") == 4);
}

TEST_CASE("h5: attributes round trip, including a 20 kB string", "[h5]") {
  TempFile file;
  std::string big;
  while (big.size() < 20 * 1024) big += "key_" + std::to_string(big.size()) + " = \"value é\"\n";
  {
    Writer w = Writer::create(file.path);
    w.write("/data/x", std::vector<double>{1.0}, "1");
    w.write_attribute("/", "scene", big);
    w.write_attribute("/", "empty", std::string());
    w.write_attribute("/", "time_ms", 12.5);
    w.write_attribute("/", "count", std::int64_t{1} << 40);
    w.write_attribute("/", "small", 3);
    w.write_attribute("/data", "note", "on a group");
    w.write_attribute("/data/x", "description", "on a dataset");
    w.write_attribute("/data/x", "description", "replaced");  // overwriting is allowed
    w.write_attribute("/meta/info", "made", "created on demand");
    w.commit();
  }
  Reader r(file.path);
  CHECK(r.read_string_attribute("/", "scene") == big);
  CHECK(r.read_string_attribute("/", "empty").empty());
  CHECK(r.read_double_attribute("/", "time_ms") == 12.5);
  CHECK(r.read_int64_attribute("/", "count") == (std::int64_t{1} << 40));
  CHECK(r.read_double_attribute("/", "small") == 3.0);
  CHECK(r.read_string_attribute("/data", "note") == "on a group");
  CHECK(r.read_string_attribute("data/x", "description") == "replaced");
  CHECK(r.read_string_attribute("/meta/info", "made") == "created on demand");
  CHECK(r.has_attribute("/data/x", "units"));
  CHECK_FALSE(r.has_attribute("/data/x", "nope"));
  CHECK_FALSE(r.has_attribute("/nope", "units"));
  CHECK_THROWS_AS(r.read_double_attribute("/", "scene"), Error);
  CHECK_THROWS_AS(r.read_string_attribute("/", "time_ms"), Error);
}

TEST_CASE("h5: fixed-length string attributes are read too", "[h5]") {
  TempFile file;
  {
    // Written through the C API, as another tool might.
    cisim::h5::Handle f(H5Fcreate(file.path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT));
    cisim::h5::Handle type(H5Tcopy(H5T_C_S1));
    H5Tset_size(type.get(), 5);
    H5Tset_strpad(type.get(), H5T_STR_NULLPAD);
    cisim::h5::Handle space(H5Screate(H5S_SCALAR));
    cisim::h5::Handle a(H5Acreate2(f.get(), "word", type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT));
    H5Awrite(a.get(), type.get(), "hello");
  }
  Reader r(file.path);
  CHECK(r.read_string_attribute("/", "word") == "hello");
}

TEST_CASE("h5: intermediate groups are created on demand", "[h5]") {
  TempFile file;
  {
    Writer w = Writer::create(file.path);
    w.write("/a/b/c/d", std::vector<double>{1, 2}, "1");
    w.write("/a/b/e", std::vector<int>{3}, "1");
    w.commit();
  }
  Reader r(file.path);
  CHECK(r.exists("/"));
  CHECK(r.exists("/a"));
  CHECK(r.exists("/a/b"));
  CHECK(r.exists("a/b/c"));
  CHECK(r.exists("/a/b/c/d"));
  CHECK(r.exists("/a/b/e"));
  CHECK_FALSE(r.exists("/a/x"));
  CHECK_FALSE(r.exists("/x/y/z"));
  CHECK_FALSE(r.exists("/a/b/c/d/e"));
  CHECK(r.read("/a/b/c/d") == std::vector<double>{1, 2});
}

TEST_CASE("h5: a Writer destroyed without commit leaves no file behind", "[h5]") {
  TempFile file;
  {
    Writer w = Writer::create(file.path);
    CHECK(w.temp_path() == TempFile::temp_of(file.path));
    w.write("/x", std::vector<double>{1, 2, 3}, "1");
    CHECK(fs::exists(w.temp_path()));
    CHECK_FALSE(fs::exists(file.path));
  }
  CHECK_FALSE(fs::exists(file.path));
  CHECK_FALSE(fs::exists(TempFile::temp_of(file.path)));

  // A moved-from writer must not remove anything; the moved-to one still cleans up.
  {
    Writer a = Writer::create(file.path);
    Writer b = std::move(a);
    b.write("/x", std::vector<double>{1}, "1");
    CHECK(fs::exists(b.temp_path()));
  }
  CHECK_FALSE(fs::exists(TempFile::temp_of(file.path)));
}

TEST_CASE("h5: commit replaces an existing file atomically", "[h5]") {
  TempFile file;
  {
    Writer w = Writer::create(file.path);
    w.write("/old", std::vector<double>{1}, "1");
    w.commit();
  }
  Writer w = Writer::create(file.path);
  w.write("/new", std::vector<double>{2}, "1");
  {
    Reader before(file.path);  // the old file is untouched until commit
    CHECK(before.exists("/old"));
    CHECK_FALSE(before.exists("/new"));
  }
  w.commit();
  CHECK_FALSE(fs::exists(TempFile::temp_of(file.path)));
  Reader after(file.path);
  CHECK(after.exists("/new"));
  CHECK_FALSE(after.exists("/old"));
  CHECK_THROWS_AS(w.write("/late", std::vector<double>{3}, "1"), Error);
  CHECK_THROWS_AS(w.commit(), Error);
}

TEST_CASE("h5: failures throw Error naming the file and the object", "[h5]") {
  TempFile file;
  const std::string missing = file.path + ".missing";
  try {
    Reader r(missing);
    FAIL("opening a missing file did not throw");
  } catch (const Error& e) {
    CHECK_THAT(e.what(), Catch::Contains(missing));
  }

  CHECK_THROWS_AS(Writer::create("/nonexistent-dir-cisim/out.h5"), Error);

  {
    Writer w = Writer::create(file.path);
    w.write("/x", std::vector<double>{1}, "1");
    try {
      w.write("/x", std::vector<double>{2}, "1");
      FAIL("writing a dataset twice did not throw");
    } catch (const Error& e) {
      CHECK_THAT(e.what(), Catch::Contains("/x") && Catch::Contains(w.temp_path()));
    }
    CHECK_THROWS_AS(w.write("/y", std::vector<double>{1}, ""), Error);
    try {
      w.write("/x/below", std::vector<double>{1}, "1");
      FAIL("writing below a dataset did not throw");
    } catch (const Error& e) {
      CHECK_THAT(e.what(), Catch::Contains("non-group") && Catch::Contains("/x"));
    }
    w.commit();
  }
  Reader r(file.path);
  try {
    (void)r.read("/group/absent");
    FAIL("reading a missing dataset did not throw");
  } catch (const Error& e) {
    CHECK_THAT(e.what(), Catch::Contains("/group/absent") && Catch::Contains(file.path));
  }
  CHECK_THROWS_AS(r.read_string_attribute("/x", "absent"), Error);
}

TEST_CASE("write_static_result writes every dataset with shapes and units", "[h5][static_output]") {
  TempFile file;
  cisim::BeamScene scene;
  scene.title = "three nodes";
  scene.source_name = "hand-made.toml";
  scene.load.tip_force_N = Eigen::Vector3d(0.0, 0.002, 0.0);
  scene.load.tip_moment_N_mm = Eigen::Vector3d(0.0, 0.0, 0.1);
  scene.load.steps = 2;

  cisim::StaticResult result;
  result.converged = true;
  result.final_state.position_mm = {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(3, 4, 0),
                                    Eigen::Vector3d(3, 4, 12)};
  result.final_state.orientation = {Eigen::Quaterniond::Identity(),
                                    Eigen::Quaterniond(0.5, 0.5, 0.5, 0.5),
                                    Eigen::Quaterniond(0.0, 1.0, 0.0, 0.0)};
  cisim::LoadStepRecord s0;
  s0.load_factor = 0.5;
  s0.tip_position_mm = Eigen::Vector3d(1, 2, 3);
  s0.newton_iterations = 4;
  s0.final_residual = 1e-12;
  s0.cuts_before = 1;
  cisim::LoadStepRecord s1 = s0;
  s1.load_factor = 1.0;
  s1.newton_iterations = 3;
  s1.cuts_before = 0;
  result.steps = {s0, s1};
  result.residual_history = {1.0, 0.5, 1e-3, 1e-8, 1e-12, 0.1, 1e-6, 1e-12};
  result.residual_history_step = {-1, -1, 0, 0, 0, 1, 1, 1};
  result.base_reaction_force_N = Eigen::Vector3d(0.0, -0.002, 0.0);
  result.base_reaction_moment_N_mm = Eigen::Vector3d(0.0, 0.0, -0.5);
  result.solve_time_ms = 4.25;

  const std::string toml = "title = \"three nodes\"\n" + std::string(20000, '#') + "\n";
  cisim::write_static_result(file.path, scene, result, toml, "cisim test build");
  CHECK_FALSE(fs::exists(TempFile::temp_of(file.path)));

  Reader r(file.path);
  CHECK(r.read_string_attribute("/", "scene") == toml);
  CHECK(r.read_string_attribute("/", "cisim_build") == "cisim test build");
  CHECK(r.read_string_attribute("/", "source") == "hand-made.toml");
  CHECK(r.read_string_attribute("/", "title") == "three nodes");
  CHECK(r.read_string_attribute("/", "status") == "converged");
  CHECK(r.read_double_attribute("/solver", "solve_time_ms") == 4.25);

  struct Expected {
    std::string path;
    std::vector<std::size_t> shape;
    std::string units;
  };
  const std::vector<Expected> expected = {
      {"/centreline/position", {3, 3}, "mm"},
      {"/centreline/orientation", {3, 4}, "1"},
      {"/centreline/deformed_arc_length", {3}, "mm"},
      {"/load_history/load_factor", {2}, "1"},
      {"/load_history/tip_position", {2, 3}, "mm"},
      {"/load_history/tip_force", {2, 3}, "mN"},
      {"/load_history/tip_moment", {2, 3}, "mN*mm"},
      {"/load_history/newton_iterations", {2}, "1"},
      {"/load_history/residual", {2}, "1"},
      {"/load_history/step_cuts", {2}, "1"},
      {"/solver/residual_history", {8}, "1"},
      {"/solver/residual_history_step", {8}, "1"},
      {"/reaction/base_force", {3}, "mN"},
      {"/reaction/base_moment", {3}, "mN*mm"},
  };
  for (const Expected& e : expected) {
    INFO(e.path);
    REQUIRE(r.exists(e.path));
    CHECK(r.shape(e.path) == e.shape);
    REQUIRE(r.has_attribute(e.path, "units"));
    CHECK(r.read_string_attribute(e.path, "units") == e.units);
    REQUIRE(r.has_attribute(e.path, "description"));
    CHECK_FALSE(r.read_string_attribute(e.path, "description").empty());
  }

  CHECK(r.read("/centreline/position") == std::vector<double>{0, 0, 0, 3, 4, 0, 3, 4, 12});
  CHECK(r.read("/centreline/orientation") ==
        std::vector<double>{1, 0, 0, 0, 0.5, 0.5, 0.5, 0.5, 0, 1, 0, 0});
  CHECK(r.read("/centreline/deformed_arc_length") == std::vector<double>{0, 5, 17});
  CHECK(r.read("/load_history/load_factor") == std::vector<double>{0.5, 1.0});
  CHECK(r.read("/load_history/tip_position") == std::vector<double>{1, 2, 3, 1, 2, 3});
  CHECK(r.read("/load_history/tip_force") == std::vector<double>{0, 1, 0, 0, 2, 0});  // mN
  CHECK(r.read("/load_history/tip_moment") == std::vector<double>{0, 0, 50, 0, 0, 100});  // mN*mm
  CHECK(r.read_int("/load_history/newton_iterations") == std::vector<int>{4, 3});
  CHECK(r.read_int("/load_history/step_cuts") == std::vector<int>{1, 0});
  CHECK(r.read("/load_history/residual") == std::vector<double>{1e-12, 1e-12});
  CHECK(r.read("/solver/residual_history") == result.residual_history);
  CHECK(r.read_int("/solver/residual_history_step") == result.residual_history_step);
  CHECK(r.read("/reaction/base_force") == std::vector<double>{0, -2, 0});
  CHECK(r.read("/reaction/base_moment") == std::vector<double>{0, 0, -500});
}

TEST_CASE("write_static_result records a failed solve", "[h5][static_output]") {
  TempFile file;
  cisim::BeamScene scene;
  cisim::StaticResult result;
  result.converged = false;
  result.failure = cisim::SolveFailure{.kind = cisim::SolveFailureKind::newton_failed, .load_factor = 0.5,
                                       .step_cuts = 12, .increment = 1.0 / 1024, .last_attempt = "a test"};
  result.final_state.position_mm = {Eigen::Vector3d::Zero()};
  result.final_state.orientation = {Eigen::Quaterniond::Identity()};
  cisim::write_static_result(file.path, scene, result, "", "");
  Reader r(file.path);
  CHECK(r.read_string_attribute("/", "status") ==
        "failed: Newton failed at load factor 0.5 after 12 step cuts (last increment 0.000977): a test");
  CHECK(r.read_string_attribute("/solver", "failure_kind") == "newton_failed");
  CHECK(r.shape("/load_history/tip_position") == std::vector<std::size_t>{0, 3});
  CHECK(r.read("/solver/residual_history").empty());
}

TEST_CASE("h5: no HDF5 identifiers stay open after writing and reading", "[h5]") {
  const ssize_t before = H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_ALL);
  {
    TempFile file;
    Writer w = Writer::create(file.path);
    w.write("/g/v", std::vector<double>(1000, 2.0), "1");
    w.write_attribute("/g", "s", "text");
    w.write_attribute("/g", "d", 1.0);
    CHECK_THROWS_AS(w.write("/g/v", std::vector<double>{1}, "1"), Error);
    w.commit();
    Reader r(file.path);
    (void)r.read("/g/v");
    (void)r.shape("/g/v");
    (void)r.read_string_attribute("/g", "s");
    (void)r.read_double_attribute("/g", "d");
    CHECK_THROWS_AS(r.read("/g/missing"), Error);
  }
  CHECK(H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_ALL) == before);
}

TEST_CASE("h5: a killed writer's temporary file is removed by the next writer, a live one's is kept", "[h5]") {
  TempFile file;
  // A writer killed while writing leaves <out>.tmp-<its pid>. Pid 999999999 exceeds any pid_max:
  // no such process. The parent of this test is alive, and so is its file.
  const std::string dead = file.path + ".tmp-999999999";
  const std::string live = file.path + ".tmp-" + std::to_string(::getppid());
  const std::string other = file.path + ".tmp-notapid";
  for (const std::string& p : {dead, live, other}) std::ofstream(p) << "half-written";
  REQUIRE(::kill(999999999, 0) == -1);
  {
    Writer w = Writer::create(file.path);
    w.write("/v", std::vector<double>{1.0}, "1");
    w.commit();
  }
  CHECK_FALSE(fs::exists(dead));
  CHECK(fs::exists(live));
  CHECK(fs::exists(other));
  CHECK(Reader(file.path).read("/v") == std::vector<double>{1.0});
  std::error_code ignored;
  fs::remove(live, ignored);
  fs::remove(other, ignored);
}

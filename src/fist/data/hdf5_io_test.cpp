#include "fist/data/hdf5_io.h"

#include <gtest/gtest.h>
#include <hdf5.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>

#include "fist/common/atomic_file.h"
#include "fist/common/error.h"
#include "fist/common/rng.h"
#include "fist/common/test_support.h"

namespace fist {
namespace {

namespace fs = std::filesystem;

// A fresh directory per test (in test_root(), removed afterwards).
class TempDir {
 public:
  TempDir() {
    static int counter = 0;
    path_ = test_dir("hdf5_" + std::to_string(counter++));
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  std::string file(const std::string& name) const { return (path_ / name).string(); }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

// Writes fixture files with the HDF5 C API, laid out the way h5py (D4RL, Minari) writes them.
class FixtureWriter {
 public:
  explicit FixtureWriter(const std::string& path) {
    file_ = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    if (file_ < 0) throw std::runtime_error("fixture: cannot create " + path);
  }
  ~FixtureWriter() { H5Fclose(file_); }
  FixtureWriter(const FixtureWriter&) = delete;
  FixtureWriter& operator=(const FixtureWriter&) = delete;

  void group(const std::string& key) {
    hid_t lcpl = intermediate_groups();
    hid_t g = H5Gcreate2(file_, key.c_str(), lcpl, H5P_DEFAULT, H5P_DEFAULT);
    if (g < 0) throw std::runtime_error("fixture: cannot create group " + key);
    H5Gclose(g);
    H5Pclose(lcpl);
  }
  void float64(const std::string& key, std::vector<hsize_t> dims, const std::vector<double>& v) {
    raw(key, dims, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, v.data());
  }
  void float32(const std::string& key, std::vector<hsize_t> dims, const std::vector<double>& v) {
    std::vector<float> f(v.begin(), v.end());
    raw(key, dims, H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, f.data());
  }
  void int32(const std::string& key, std::vector<hsize_t> dims, const std::vector<int32_t>& v) {
    raw(key, dims, H5T_STD_I32LE, H5T_NATIVE_INT32, v.data());
  }
  void uint8(const std::string& key, std::vector<hsize_t> dims, const std::vector<uint8_t>& v) {
    raw(key, dims, H5T_STD_U8LE, H5T_NATIVE_UINT8, v.data());
  }
  // numpy bool as h5py stores it: an int8 enum {FALSE: 0, TRUE: 1}.
  void boolean(const std::string& key, std::vector<hsize_t> dims, const std::vector<int8_t>& v) {
    hid_t t = H5Tenum_create(H5T_NATIVE_INT8);
    const int8_t no = 0, yes = 1;
    H5Tenum_insert(t, "FALSE", &no);
    H5Tenum_insert(t, "TRUE", &yes);
    raw(key, dims, t, t, v.data());
    H5Tclose(t);
  }
  void string(const std::string& key, const std::string& text) {
    hid_t t = H5Tcopy(H5T_C_S1);
    H5Tset_size(t, text.size() + 1);
    raw(key, {1}, t, t, text.c_str());
    H5Tclose(t);
  }

  // A float64 dataset whose header claims `dims` but whose data were never written (HDF5 allocates
  // storage late), chunked `chunk` when given, with gzip when `gzip`: what a corrupt or hostile
  // header looks like to a reader.
  void claimed(const std::string& key, std::vector<hsize_t> dims, std::vector<hsize_t> chunk = {}, bool gzip = false) {
    hid_t space = H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr);
    hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
    if (!chunk.empty()) H5Pset_chunk(dcpl, static_cast<int>(chunk.size()), chunk.data());
    if (gzip) H5Pset_deflate(dcpl, 4);
    hid_t ds = H5Dcreate2(file_, key.c_str(), H5T_IEEE_F64LE, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
    if (ds < 0) throw std::runtime_error("fixture: cannot create " + key);
    H5Dclose(ds);
    H5Pclose(dcpl);
    H5Sclose(space);
  }

 private:
  static hid_t intermediate_groups() {
    hid_t lcpl = H5Pcreate(H5P_LINK_CREATE);
    H5Pset_create_intermediate_group(lcpl, 1);
    return lcpl;
  }
  void raw(const std::string& key, const std::vector<hsize_t>& dims, hid_t file_type, hid_t mem_type,
           const void* data) {
    hid_t space = H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr);
    hid_t lcpl = intermediate_groups();
    hid_t ds = H5Dcreate2(file_, key.c_str(), file_type, space, lcpl, H5P_DEFAULT, H5P_DEFAULT);
    if (ds < 0) throw std::runtime_error("fixture: cannot create " + key);
    H5Dwrite(ds, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data);
    H5Dclose(ds);
    H5Pclose(lcpl);
    H5Sclose(space);
  }
  hid_t file_ = -1;
};

// Random dataset; values rounded to float when stored as float32 so that round trips are exact.
Dataset random_dataset(int64_t n, Precision precision, bool with_infos, uint64_t seed = 1) {
  Rng rng(seed);
  auto value = [&](double scale) {
    const double x = rng.normal() * scale;
    return precision == Precision::Float32 ? static_cast<double>(static_cast<float>(x)) : x;
  };
  auto fill = [&](int64_t cols, double scale) {
    Array2D a(n, cols);
    for (auto& x : a.values) x = value(scale);
    return a;
  };
  Dataset d;
  d.precision = precision;
  d.observations = fill(4, 3.0);
  d.actions = fill(2, 1.0);
  for (int64_t i = 0; i < n; ++i) {
    d.rewards.push_back(value(1.0));
    d.terminals.push_back(i % 17 == 16);
    d.timeouts.push_back(i % 10 == 9 && i % 17 != 16);
  }
  if (with_infos) {
    d.infos["goal"] = fill(2, 5.0);
    d.infos["qvel"] = fill(2, 0.1);
    d.infos["score"] = fill(1, 1.0);
    d.infos["nested/inner"] = fill(3, 1e-3);
  }
  return d;
}

// Layout facts about a dataset in a written file, read with the C API.
struct StoredInfo {
  H5T_class_t type_class;
  size_t type_size;
  int rank;
  int filters;
};
StoredInfo stored_info(const std::string& path, const std::string& key) {
  hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  hid_t ds = H5Dopen2(file, key.c_str(), H5P_DEFAULT);
  hid_t type = H5Dget_type(ds);
  hid_t space = H5Dget_space(ds);
  hid_t dcpl = H5Dget_create_plist(ds);
  StoredInfo info{H5Tget_class(type), H5Tget_size(type), H5Sget_simple_extent_ndims(space), H5Pget_nfilters(dcpl)};
  H5Pclose(dcpl);
  H5Sclose(space);
  H5Tclose(type);
  H5Dclose(ds);
  H5Fclose(file);
  return info;
}

// A minimal valid D4RL file with `n` rows; callers add or leave out keys through `skip`.
void write_d4rl_fixture(const std::string& path, int64_t n, const std::string& skip = "",
                        const std::function<void(FixtureWriter&)>& extra = {}) {
  FixtureWriter w(path);
  const auto rows = static_cast<hsize_t>(n);
  std::vector<double> obs(static_cast<size_t>(n * 2)), act(static_cast<size_t>(n)), rew(static_cast<size_t>(n));
  for (size_t i = 0; i < obs.size(); ++i) obs[i] = 0.5 * static_cast<double>(i);
  for (size_t i = 0; i < act.size(); ++i) act[i] = -0.25 * static_cast<double>(i);
  std::vector<int8_t> flags(static_cast<size_t>(n), 0);
  if (skip != "observations") w.float32("observations", {rows, 2}, obs);
  if (skip != "actions") w.float32("actions", {rows, 1}, act);
  if (skip != "rewards") w.float32("rewards", {rows}, rew);
  if (skip != "terminals") w.boolean("terminals", {rows}, flags);
  if (skip != "timeouts") w.boolean("timeouts", {rows}, flags);
  if (extra) extra(w);
}

// ---------------------------------------------------------------------------------------------

struct RoundTripCase {
  Precision precision;
  bool gzip;
};

class Hdf5RoundTrip : public ::testing::TestWithParam<RoundTripCase> {};

TEST_P(Hdf5RoundTrip, WriteThenReadIsBitExact) {
  TempDir dir;
  const std::string path = dir.file("data.hdf5");
  const Dataset original = random_dataset(257, GetParam().precision, /*with_infos=*/true);
  WriteOptions options;
  options.gzip = GetParam().gzip;
  write_d4rl(path, original, options);

  const Dataset loaded = read_d4rl(path);
  EXPECT_TRUE(loaded == original);
  EXPECT_EQ(loaded.precision, original.precision);
  EXPECT_EQ(loaded.infos.size(), 4u);
  EXPECT_TRUE(read_dataset(path) == original);
  EXPECT_EQ(detect_layout(path), DatasetLayout::D4RL);

  // Stored types and filters are as documented.
  const size_t real_size = GetParam().precision == Precision::Float32 ? 4 : 8;
  for (const char* key : {"observations", "actions", "rewards", "infos/goal", "infos/nested/inner"}) {
    const StoredInfo info = stored_info(path, key);
    EXPECT_EQ(info.type_class, H5T_FLOAT) << key;
    EXPECT_EQ(info.type_size, real_size) << key;
    EXPECT_EQ(info.filters, GetParam().gzip ? 2 : 0) << key;  // shuffle + deflate
  }
  const StoredInfo terminals = stored_info(path, "terminals");
  EXPECT_EQ(terminals.type_class, H5T_ENUM);
  EXPECT_EQ(terminals.type_size, 1u);
  EXPECT_EQ(terminals.rank, 1);
  EXPECT_EQ(stored_info(path, "rewards").rank, 1);

  // Atomic write: only the target is left behind.
  int entries = 0;
  for (const auto& entry : fs::directory_iterator(dir.path())) {
    (void)entry;
    ++entries;
  }
  EXPECT_EQ(entries, 1);
}

INSTANTIATE_TEST_SUITE_P(PrecisionAndGzip, Hdf5RoundTrip,
                         ::testing::Values(RoundTripCase{Precision::Float32, false},
                                           RoundTripCase{Precision::Float32, true},
                                           RoundTripCase{Precision::Float64, false},
                                           RoundTripCase{Precision::Float64, true}),
                         [](const ::testing::TestParamInfo<RoundTripCase>& info) {
                           return std::string(info.param.precision == Precision::Float32 ? "Float32" : "Float64") +
                                  (info.param.gzip ? "Gzip" : "Plain");
                         });

TEST(Hdf5Write, OverwritesAnExistingFileAndCompresses) {
  TempDir dir;
  const std::string path = dir.file("out/data.hdf5");  // parent directory is created
  Dataset zeros = random_dataset(5000, Precision::Float64, false);
  std::fill(zeros.observations.values.begin(), zeros.observations.values.end(), 0.0);
  write_d4rl(path, random_dataset(10, Precision::Float32, true));
  write_d4rl(path, zeros);
  EXPECT_TRUE(read_d4rl(path) == zeros);
  const auto plain_size = fs::file_size(path);
  WriteOptions gzip;
  gzip.gzip = true;
  gzip.gzip_level = 9;
  write_d4rl(path, zeros, gzip);
  EXPECT_TRUE(read_d4rl(path) == zeros);
  EXPECT_LT(fs::file_size(path), plain_size);
}

TEST(Hdf5Write, KeepsFloat64InfosOfAFloat32Dataset) {
  // As in published D4RL files: float32 observations, float64 infos and rewards.
  TempDir dir;
  const std::string path = dir.file("mixed.hdf5");
  Dataset mixed = random_dataset(20, Precision::Float32, true);
  mixed.infos["qpos"] = Array2D(20, 2);
  for (auto& x : mixed.infos["qpos"].values) x = 0.1;  // not a float
  mixed.rewards[3] = 1.0 / 3.0;
  write_d4rl(path, mixed);
  EXPECT_TRUE(read_d4rl(path) == mixed);
  EXPECT_EQ(stored_info(path, "infos/qpos").type_size, 8u);
  EXPECT_EQ(stored_info(path, "rewards").type_size, 8u);
  EXPECT_EQ(stored_info(path, "infos/goal").type_size, 4u);
  EXPECT_EQ(stored_info(path, "observations").type_size, 4u);
}

TEST(Hdf5Write, RejectsBadInputsWithoutTouchingTheTarget) {
  TempDir dir;
  const std::string path = dir.file("data.hdf5");
  WriteOptions bad_level;
  bad_level.gzip = true;
  bad_level.gzip_level = 12;
  expect_error([&] { write_d4rl(path, random_dataset(4, Precision::Float32, false), bad_level); },
               {path, "gzip level"});

  Dataset huge = random_dataset(4, Precision::Float32, false);
  huge.actions.at(2, 1) = 1e300;
  expect_error([&] { write_d4rl(path, huge); }, {path, "'actions'", "row 2", "float32"});

  Dataset ragged = random_dataset(4, Precision::Float32, false);
  ragged.rewards.pop_back();
  expect_error([&] { write_d4rl(path, ragged); }, {path, "'rewards'", "ragged"});
  EXPECT_FALSE(fs::exists(path));
  EXPECT_TRUE(fs::is_empty(dir.path()));  // no temporary left behind
}

TEST(Hdf5Read, SkipsInfosWhenAsked) {
  TempDir dir;
  const std::string path = dir.file("data.hdf5");
  const Dataset original = random_dataset(30, Precision::Float32, true);
  write_d4rl(path, original);
  ReadOptions options;
  options.load_infos = false;
  const Dataset loaded = read_d4rl(path, options);
  EXPECT_TRUE(loaded.infos.empty());
  EXPECT_TRUE(loaded.observations == original.observations);
}

TEST(Hdf5Read, SilencesHdf5ErrorPrintingAndRestoresTheHandler) {
  TempDir dir;
  const std::string path = dir.file("no_actions.hdf5");
  write_d4rl_fixture(path, 3, "actions");
  H5E_auto2_t before_handler = nullptr;
  void* before_data = nullptr;
  H5Eget_auto2(H5E_DEFAULT, &before_handler, &before_data);
  ::testing::internal::CaptureStderr();
  expect_error([&] { read_d4rl(path); }, {path, "missing key 'actions'"});
  expect_error([&] { read_d4rl(dir.file("missing.hdf5")); }, {dir.file("missing.hdf5"), "does not exist"});
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "");
  H5E_auto2_t after_handler = nullptr;
  void* after_data = nullptr;
  H5Eget_auto2(H5E_DEFAULT, &after_handler, &after_data);
  EXPECT_EQ(before_handler, after_handler);
  EXPECT_EQ(before_data, after_data);
}

// ---------------------------------------------------------------------------------------------
// D4RL files as published

TEST(Hdf5D4rl, LoadsColumnShapedFloat64FilesWithBoolFlags) {
  TempDir dir;
  const std::string path = dir.file("maze2d.hdf5");
  {
    FixtureWriter w(path);
    w.float64("observations", {4, 3}, {0.1, 0.2, 0.3, 1.1, 1.2, 1.3, 2.1, 2.2, 2.3, 3.1, 3.2, 3.3});
    w.float64("actions", {4, 2}, {1, -1, 0.5, -0.5, 0.25, -0.25, 0, 0});
    w.float64("rewards", {4, 1}, {0, 1, 0, 1});
    w.boolean("terminals", {4, 1}, {0, 0, 1, 0});
    w.float32("timeouts", {4, 1}, {0, 1, 0, 0});
    w.float64("infos/goal", {4, 2}, {9, 8, 9, 8, 9, 8, 9, 8});
    w.float32("infos/action_log_probs", {4}, {-1, -2, -3, -4});
    w.group("metadata");
    w.string("metadata/algorithm", "waypoint controller");  // not an info: ignored
  }
  const Dataset d = read_d4rl(path);
  EXPECT_EQ(d.precision, Precision::Float64);
  EXPECT_EQ(d.size(), 4);
  EXPECT_EQ(d.observation_dim(), 3);
  EXPECT_EQ(d.action_dim(), 2);
  EXPECT_EQ(d.observations.at(2, 1), 2.2);  // float64 kept exactly
  EXPECT_EQ(d.actions.at(1, 0), 0.5);
  EXPECT_EQ(d.rewards, (std::vector<double>{0, 1, 0, 1}));
  EXPECT_EQ(d.terminals, (std::vector<uint8_t>{0, 0, 1, 0}));
  EXPECT_EQ(d.timeouts, (std::vector<uint8_t>{0, 1, 0, 0}));
  ASSERT_EQ(d.infos.count("goal"), 1u);
  EXPECT_EQ(d.infos.at("goal").cols, 2);
  ASSERT_EQ(d.infos.count("action_log_probs"), 1u);
  EXPECT_EQ(d.infos.at("action_log_probs").cols, 1);
  EXPECT_EQ(d.infos.at("action_log_probs").at(3, 0), -4.0);
}

TEST(Hdf5D4rl, Float32FilesSetFloat32Precision) {
  TempDir dir;
  const std::string path = dir.file("f32.hdf5");
  write_d4rl_fixture(path, 5);
  const Dataset d = read_d4rl(path);
  EXPECT_EQ(d.precision, Precision::Float32);
  EXPECT_EQ(d.observations.at(4, 1), 4.5);
}

TEST(Hdf5D4rl, AnyNonzeroFlagIsSetWhateverTheStorageType) {
  TempDir dir;
  const std::string path = dir.file("flags.hdf5");
  write_d4rl_fixture(path, 4, "terminals", [](FixtureWriter& w) { w.int32("terminals", {4}, {0, 2, -1, 0}); });
  EXPECT_EQ(read_d4rl(path).terminals, (std::vector<uint8_t>{0, 1, 1, 0}));

  const std::string path2 = dir.file("flags2.hdf5");
  write_d4rl_fixture(path2, 3, "timeouts", [](FixtureWriter& w) { w.uint8("timeouts", {3}, {0, 0, 255}); });
  EXPECT_EQ(read_d4rl(path2).timeouts, (std::vector<uint8_t>{0, 0, 1}));
}

TEST(Hdf5D4rl, MissingTimeoutsReadAsZeros) {
  TempDir dir;
  const std::string path = dir.file("no_timeouts.hdf5");
  write_d4rl_fixture(path, 6, "timeouts");
  const Dataset d = read_d4rl(path);
  EXPECT_EQ(d.timeouts, std::vector<uint8_t>(6, 0));
}

// ---------------------------------------------------------------------------------------------
// Minari

// One Minari episode group with `steps` steps; observation row t is (10 * id + t, -t).
void write_minari_episode(FixtureWriter& w, int id, int steps, bool terminated, bool truncated) {
  const std::string g = "episode_" + std::to_string(id) + "/";
  const auto t = static_cast<hsize_t>(steps);
  std::vector<double> obs, act, rew;
  for (int i = 0; i <= steps; ++i) {
    obs.push_back(10.0 * id + i);
    obs.push_back(-i);
  }
  for (int i = 0; i < steps; ++i) {
    act.push_back(0.5 * i);
    rew.push_back(id + 0.25 * i);
  }
  std::vector<int8_t> terminations(t, 0), truncations(t, 0);
  if (terminated) terminations.back() = 1;
  if (truncated) truncations.back() = 1;
  w.float32(g + "observations", {t + 1, 2}, obs);
  w.float32(g + "actions", {t, 1}, act);
  w.float64(g + "rewards", {t}, rew);
  w.boolean(g + "terminations", {t}, terminations);
  w.boolean(g + "truncations", {t}, truncations);
  std::vector<double> success(t + 1, 0.0);  // recorded at reset and after each step
  success.back() = 1.0;
  w.float64(g + "infos/success", {t + 1}, success);
  std::vector<double> per_step(t, id);  // some writers record only per step
  w.float64(g + "infos/extra/per_step", {t}, per_step);
}

TEST(Hdf5Minari, FlattensEpisodesInIdOrder) {
  TempDir dir;
  const std::string path = dir.file("main_data.hdf5");
  {
    FixtureWriter w(path);
    write_minari_episode(w, 10, 2, /*terminated=*/true, false);
    write_minari_episode(w, 2, 3, false, /*truncated=*/true);
    write_minari_episode(w, 7, 2, false, false);  // neither flag: the end is forced anyway
  }
  const Dataset d = read_minari(path);
  ASSERT_EQ(d.size(), 7);
  EXPECT_EQ(d.precision, Precision::Float32);
  EXPECT_EQ(d.observation_dim(), 2);
  EXPECT_EQ(d.action_dim(), 1);
  // episode_2 (rows 0-2), episode_7 (rows 3-4), episode_10 (rows 5-6); final observations dropped.
  const std::vector<double> first_column = {20, 21, 22, 70, 71, 100, 101};
  for (int64_t i = 0; i < d.size(); ++i) EXPECT_EQ(d.observations.at(i, 0), first_column[i]) << "row " << i;
  EXPECT_EQ(d.actions.at(2, 0), 1.0);
  EXPECT_EQ(d.rewards, (std::vector<double>{2, 2.25, 2.5, 7, 7.25, 10, 10.25}));
  EXPECT_EQ(d.terminals, (std::vector<uint8_t>{0, 0, 0, 0, 0, 0, 1}));
  EXPECT_EQ(d.timeouts, (std::vector<uint8_t>{0, 0, 1, 0, 1, 0, 0}));
  ASSERT_EQ(d.infos.count("success"), 1u);
  ASSERT_EQ(d.infos.count("extra/per_step"), 1u);
  EXPECT_EQ(d.infos.at("success").rows, 7);
  EXPECT_EQ(d.infos.at("success").values, std::vector<double>(7, 0.0));  // the final info is dropped too
  EXPECT_EQ(d.infos.at("extra/per_step").values, (std::vector<double>{2, 2, 2, 7, 7, 10, 10}));
  // The final observations, one per episode: (10 * id + T, -T).
  ASSERT_EQ(d.final_observations.rows, 3);
  EXPECT_EQ(d.final_observations.values, (std::vector<double>{23, -3, 72, -2, 102, -2}));
  EXPECT_TRUE(d.observation_keys.empty());

  const std::vector<Episode> episodes = split_episodes(d);
  ASSERT_EQ(episodes.size(), 3u);
  EXPECT_EQ(episodes[0].length(), 3);
  EXPECT_EQ(episodes[1].length(), 2);
  EXPECT_EQ(episodes[2].length(), 2);

  EXPECT_EQ(detect_layout(path), DatasetLayout::Minari);
  EXPECT_TRUE(read_dataset(path) == d);
}

TEST(Hdf5Minari, AcceptsTheDatasetDirectory) {
  TempDir dir;
  fs::create_directories(dir.path() / "pointmaze-v1" / "data");
  const std::string path = (dir.path() / "pointmaze-v1" / "data" / "main_data.hdf5").string();
  {
    FixtureWriter w(path);
    write_minari_episode(w, 0, 4, false, true);
  }
  const Dataset d = read_dataset((dir.path() / "pointmaze-v1").string());
  EXPECT_EQ(d.size(), 4);
  expect_error([&] { read_dataset(dir.path().string()); }, {dir.path().string(), "directory"});
}

// A goal-conditioned episode as Minari's storage writes one (a group per dictionary key), with
// `steps` steps: observation row t is (t, 10 + t, 20 + t, 30 + t), achieved_goal (t, -t),
// desired_goal (5, 6); desired_goal holds nested keys when `nested_goal`.
void write_dict_episode(FixtureWriter& w, int id, int steps, bool nested_goal = false) {
  const std::string g = "episode_" + std::to_string(id) + "/";
  const auto t = static_cast<hsize_t>(steps);
  std::vector<double> observation, achieved, desired;
  for (int i = 0; i <= steps; ++i) {
    for (int k = 0; k < 4; ++k) observation.push_back(10.0 * k + i + 100.0 * id);
    achieved.insert(achieved.end(), {double(i), double(-i)});
    desired.insert(desired.end(), {5.0, 6.0});
  }
  w.float64(g + "observations/observation", {t + 1, 4}, observation);
  w.float64(g + "observations/achieved_goal", {t + 1, 2}, achieved);
  if (nested_goal) {
    w.float64(g + "observations/desired_goal/kettle", {t + 1, 2}, desired);
    w.float64(g + "observations/desired_goal/burner", {t + 1}, std::vector<double>(t + 1, 7.0));
  } else {
    w.float64(g + "observations/desired_goal", {t + 1, 2}, desired);
  }
  w.float32(g + "actions", {t, 2}, std::vector<double>(2 * t, 0.5));
  w.float64(g + "rewards", {t}, std::vector<double>(t, 0.0));
  std::vector<int8_t> truncations(t, 0);
  truncations.back() = 1;
  w.boolean(g + "terminations", {t}, std::vector<int8_t>(t, 0));
  w.boolean(g + "truncations", {t}, truncations);
}

void write_text(const std::string& path, const std::string& text) {
  std::ofstream(path) << text;
}

TEST(Hdf5Minari, DictObservationsFlattenInTheDefaultOrder) {
  TempDir dir;
  const std::string path = dir.file("main_data.hdf5");
  {
    FixtureWriter w(path);
    write_dict_episode(w, 0, 3);
    write_dict_episode(w, 1, 2);
  }
  const Dataset d = read_dataset(path);
  // No dataset id: a goal-conditioned observation, observation (4) then desired_goal (2).
  ASSERT_EQ(d.observation_keys, (std::vector<ObservationPart>{{"observation", 4}, {"desired_goal", 2}}));
  ASSERT_EQ(d.observation_dim(), 6);
  ASSERT_EQ(d.size(), 5);
  EXPECT_EQ(d.precision, Precision::Float64);
  const std::vector<double> row4 = {101, 111, 121, 131, 5, 6};  // episode 1, t = 1
  for (int k = 0; k < 6; ++k) EXPECT_EQ(d.observations.at(4, k), row4[k]);
  // The final observations (t = T) are kept aside, one per episode.
  ASSERT_EQ(d.final_observations.rows, 2);
  EXPECT_EQ(d.final_observations.at(0, 0), 3.0);
  EXPECT_EQ(d.final_observations.at(1, 0), 102.0);
  EXPECT_EQ(d.final_observations.at(1, 5), 6.0);
}

TEST(Hdf5Minari, ChosenKeysSetTheColumnsAndAGroupKeyTakesItsDatasetsInNameOrder) {
  TempDir dir;
  const std::string path = dir.file("main_data.hdf5");
  {
    FixtureWriter w(path);
    write_dict_episode(w, 0, 2, /*nested_goal=*/true);
  }
  ReadOptions options;
  options.observation_keys = {"achieved_goal", "desired_goal", "observation"};
  const Dataset d = read_dataset(path, options);
  ASSERT_EQ(d.observation_keys,
            (std::vector<ObservationPart>{{"achieved_goal", 2}, {"desired_goal", 3}, {"observation", 4}}));
  // desired_goal/burner (1 column) comes before desired_goal/kettle (2).
  const std::vector<double> row1 = {1, -1, 7, 5, 6, 1, 11, 21, 31};
  for (int k = 0; k < 9; ++k) EXPECT_EQ(d.observations.at(1, k), row1[k]) << k;

  options.observation_keys = {"desired_goal/kettle"};
  EXPECT_EQ(read_dataset(path, options).observation_dim(), 2);
  // Without keys: observation, then the goal group.
  EXPECT_EQ(read_dataset(path).observation_dim(), 7);

  options.observation_keys = {"goal"};
  expect_error([&] { read_dataset(path, options); },
               {path, "observation key 'goal'", "'achieved_goal'", "'desired_goal/kettle'", "--observation-keys"});
  options.observation_keys = {"desired_goal", "desired_goal/kettle"};
  expect_error([&] { read_dataset(path, options); }, {path, "repeats 'desired_goal/kettle'"});
}

TEST(Hdf5Minari, ObservationKeysOnAFlatFileAreAnError) {
  TempDir dir;
  const std::string path = dir.file("main_data.hdf5");
  {
    FixtureWriter w(path);
    write_minari_episode(w, 0, 2, false, true);
  }
  ReadOptions options;
  options.observation_keys = {"observation"};
  expect_error([&] { read_dataset(path, options); }, {path, "'episode_0/observations'", "one array"});
}

// Minari's metadata.json: spaces as JSON strings with Python's Infinity, counts, the dataset id.
std::string minari_metadata(int episodes, int steps, const std::string& id, int observation_width = 4) {
  const std::string observation_space =
      "{\\\"type\\\": \\\"Dict\\\", \\\"subspaces\\\": {\\\"achieved_goal\\\": {\\\"type\\\": \\\"Box\\\", "
      "\\\"dtype\\\": \\\"float64\\\", \\\"shape\\\": [2], \\\"low\\\": [-Infinity, -Infinity], \\\"high\\\": "
      "[Infinity, Infinity]}, \\\"desired_goal\\\": {\\\"type\\\": \\\"Box\\\", \\\"dtype\\\": \\\"float64\\\", "
      "\\\"shape\\\": [2], \\\"low\\\": [-Infinity, -Infinity], \\\"high\\\": [Infinity, Infinity]}, "
      "\\\"observation\\\": {\\\"type\\\": \\\"Box\\\", \\\"dtype\\\": \\\"float64\\\", \\\"shape\\\": [" +
      std::to_string(observation_width) + "], \\\"low\\\": [], \\\"high\\\": []}}}";
  return "{\"total_episodes\": " + std::to_string(episodes) + ", \"total_steps\": " + std::to_string(steps) +
         ", \"data_format\": \"hdf5\", \"observation_space\": \"" + observation_space +
         "\", \"action_space\": \"{\\\"type\\\": \\\"Box\\\", \\\"dtype\\\": \\\"float32\\\", \\\"shape\\\": [2], "
         "\\\"low\\\": [-1.0, -1.0], \\\"high\\\": [1.0, 1.0]}\", \"dataset_id\": \"" + id +
         "\", \"minari_version\": \"0.4.3\"}";
}

TEST(Hdf5Minari, MetadataJsonGivesTheDatasetIdAndIsCheckedAgainstTheFile) {
  TempDir dir;
  fs::create_directories(dir.path() / "large-v1" / "data");
  const std::string data_dir = (dir.path() / "large-v1" / "data").string();
  const std::string path = data_dir + "/main_data.hdf5", metadata = data_dir + "/metadata.json";
  {
    FixtureWriter w(path);
    write_dict_episode(w, 0, 3);
  }
  // D4RL's antmaze in Minari: achieved_goal (x, y) then observation make D4RL's qpos + qvel.
  write_text(metadata, minari_metadata(1, 3, "D4RL/antmaze/large-diverse-v1"));
  const Dataset d = read_dataset((dir.path() / "large-v1").string());
  EXPECT_EQ(d.dataset_id, "D4RL/antmaze/large-diverse-v1");
  EXPECT_EQ(d.observation_keys, (std::vector<ObservationPart>{{"achieved_goal", 2}, {"observation", 4}}));
  write_text(metadata, minari_metadata(1, 3, "D4RL/pointmaze/large-v2"));
  EXPECT_EQ(read_dataset(path).observation_keys, (std::vector<ObservationPart>{{"observation", 4}}));

  write_text(metadata, minari_metadata(1, 4, "D4RL/pointmaze/large-v2"));
  expect_error([&] { read_dataset(path); }, {metadata, "'total_steps'", "says 4", "holds 3 steps"});
  write_text(metadata, minari_metadata(2, 3, "D4RL/pointmaze/large-v2"));
  expect_error([&] { read_dataset(path); }, {metadata, "'total_episodes'", "holds 1 episodes"});
  write_text(metadata, minari_metadata(1, 3, "D4RL/pointmaze/large-v2", 5));
  expect_error([&] { read_dataset(path); }, {metadata, "'observation_space'", "'observation' 5 wide", "4 columns"});
  write_text(metadata, "{\"total_steps\": 3,");
  expect_error([&] { read_dataset(path); }, {metadata, "not valid JSON"});
  write_text(metadata, "{\"data_format\": \"arrow\"}");
  expect_error([&] { read_dataset(path); }, {metadata, "'data_format'", "arrow", "hdf5"});
}

TEST(Hdf5Minari, DefaultKeysFollowTheDatasetId) {
  const std::vector<std::string> goal_env = {"achieved_goal", "desired_goal", "observation"};
  EXPECT_EQ(default_observation_keys(goal_env, "D4RL/antmaze/medium-play-v1"),
            (std::vector<std::string>{"achieved_goal", "observation"}));
  EXPECT_EQ(default_observation_keys(goal_env, "D4RL/kitchen/mixed-v2"), (std::vector<std::string>{"observation"}));
  EXPECT_EQ(default_observation_keys(goal_env, "mine/reach-v0"),
            (std::vector<std::string>{"observation", "desired_goal"}));
  EXPECT_EQ(default_observation_keys({"image", "depth"}, ""), (std::vector<std::string>{"depth", "image"}));
}

// A dataset with final observations, dictionary observation keys and infos, in float32.
Dataset minari_ready_dataset() {
  Dataset d;
  d.precision = Precision::Float32;
  const int64_t n = 7;
  d.observations = Array2D(n, 5);
  d.actions = Array2D(n, 2);
  for (int64_t i = 0; i < n; ++i) {
    for (int k = 0; k < 5; ++k) d.observations.at(i, k) = static_cast<float>(0.1 * i + k);
    for (int k = 0; k < 2; ++k) d.actions.at(i, k) = static_cast<float>(-0.3 * i + k);
  }
  d.rewards = {0, 0.5, 1, 0, 0, 0.1, 2};
  d.terminals = {0, 0, 1, 0, 0, 0, 0};
  d.timeouts = {0, 0, 0, 0, 1, 0, 1};
  d.infos["goal"] = Array2D(n, 2);
  d.infos["goal"].at(3, 1) = 0.3;  // not a float32: kept as float64
  d.infos["nested/flag"] = Array2D(n, 1);
  d.observation_keys = {{"observation", 3}, {"desired_goal/xy", 2}};
  d.final_observations = Array2D(3, 5);
  for (int64_t e = 0; e < 3; ++e)
    for (int k = 0; k < 5; ++k) d.final_observations.at(e, k) = static_cast<float>(-e - 0.25 * k);
  return d;
}

TEST(Hdf5Minari, WrittenFolderReadsBackBitExact) {
  TempDir dir;
  const Dataset d = minari_ready_dataset();
  const std::string out = (dir.path() / "fist" / "toy-v3").string();
  WriteOptions options;
  options.layout = DatasetLayout::Minari;
  options.action_low = {-1, -1};
  options.action_high = {1, 1};
  write_dataset(out, d, options);
  EXPECT_TRUE(fs::is_regular_file(out + "/data/main_data.hdf5"));
  const std::string metadata = read_text_file(out + "/data/metadata.json");
  for (const char* expected : {"\"total_episodes\": 3", "\"total_steps\": 7", "\"dataset_id\": \"toy-v3\"",
                               "\"minari_version\"", "Infinity", "\"data_format\": \"hdf5\""})
    EXPECT_NE(metadata.find(expected), std::string::npos) << expected << " in " << metadata;

  const Dataset back = read_dataset(out);
  EXPECT_TRUE(back == d);
  EXPECT_EQ(back.final_observations, d.final_observations);
  EXPECT_EQ(back.observation_keys, d.observation_keys);
  EXPECT_EQ(back.dataset_id, "toy-v3");
  EXPECT_EQ(back.infos.at("goal").at(3, 1), 0.3);

  // Rewritten with gzip and an id of its own: the same data.
  options.gzip = true;
  options.dataset_id = "fist/toy-v3";
  write_minari(out, back, options);
  const Dataset again = read_dataset(out);
  EXPECT_TRUE(again == d);
  EXPECT_EQ(again.final_observations, d.final_observations);
  EXPECT_EQ(again.dataset_id, "fist/toy-v3");
}

TEST(Hdf5Minari, DataWithoutFinalObservationsNeedDropLastStep) {
  TempDir dir;
  Dataset d = minari_ready_dataset();
  d.final_observations = Array2D();
  d.observation_keys.clear();
  const std::string out = dir.file("from-d4rl");
  expect_error([&] { write_minari(out, d); }, {out, "final observations", "drop_last_step"});
  WriteOptions options;
  options.drop_last_step = true;
  write_minari(out, d, options);
  const Dataset back = read_dataset(out);
  // Episodes of 3, 2 and 2 rows keep 2, 1 and 1 steps; each last row became the final observation.
  ASSERT_EQ(back.size(), 4);
  EXPECT_EQ(back.observations.at(2, 0), d.observations.at(3, 0));
  EXPECT_EQ(back.final_observations.at(0, 0), d.observations.at(2, 0));
  EXPECT_EQ(back.terminals, (std::vector<uint8_t>{0, 1, 0, 0}));
  EXPECT_EQ(back.timeouts, (std::vector<uint8_t>{0, 0, 1, 1}));

  options.dataset_id = "no version";
  expect_error([&] { write_minari(out, d, options); }, {out, "'no version'", "name-v<version>"});
  options.dataset_id.clear();
  options.action_low = {-1};
  expect_error([&] { write_minari(out, d, options); }, {out, "action bounds", "expected 2"});
}

TEST(Hdf5Minari, ChecksObservationRowsAndNamesTheEpisodeOfANaN) {
  TempDir dir;
  const std::string path = dir.file("short.hdf5");
  {
    FixtureWriter w(path);
    write_minari_episode(w, 0, 2, false, true);
    w.float32("episode_1/observations", {2, 2}, {0, 0, 1, 1});  // T rows instead of T+1
    w.float32("episode_1/actions", {2, 1}, {0, 0});
    w.float32("episode_1/rewards", {2}, {0, 0});
    w.boolean("episode_1/terminations", {2}, {0, 0});
    w.boolean("episode_1/truncations", {2}, {0, 1});
  }
  expect_error([&] { read_minari(path); }, {path, "'episode_1/observations'", "has 2 rows", "expected 3"});

  const std::string nan_path = dir.file("nan.hdf5");
  {
    FixtureWriter w(nan_path);
    write_minari_episode(w, 0, 2, false, true);
    const double nan = std::numeric_limits<double>::quiet_NaN();
    w.float32("episode_1/observations", {4, 2}, {0, 0, 1, nan, 2, 2, 3, 3});
    w.float32("episode_1/actions", {3, 1}, {0, 0, 0});
    w.float32("episode_1/rewards", {3}, {0, 0, 0});
    w.boolean("episode_1/terminations", {3}, {0, 0, 0});
    w.boolean("episode_1/truncations", {3}, {0, 0, 1});
  }
  expect_error([&] { read_minari(nan_path); }, {nan_path, "episode_1", "'observations'", "row 1", "column 1"});
}

TEST(Hdf5Minari, FileWithoutEpisodesIsAnError) {
  TempDir dir;
  const std::string path = dir.file("d4rl.hdf5");
  write_d4rl_fixture(path, 3);
  expect_error([&] { read_minari(path); }, {path, "episode_"});
}

// ---------------------------------------------------------------------------------------------
// Bad inputs: every message names the file and the key at fault.

TEST(Hdf5Errors, MissingObservations) {
  TempDir dir;
  const std::string path = dir.file("no_obs.hdf5");
  write_d4rl_fixture(path, 3, "observations");
  expect_error([&] { read_d4rl(path); }, {path, "missing key 'observations'"});
  expect_error([&] { read_dataset(path); }, {path, "missing key 'observations'"});
}

TEST(Hdf5Errors, MissingActions) {
  TempDir dir;
  const std::string path = dir.file("no_actions.hdf5");
  write_d4rl_fixture(path, 3, "actions");
  expect_error([&] { read_d4rl(path); }, {path, "missing key 'actions'"});
  expect_error([&] { read_dataset(path); }, {path, "missing key 'actions'"});
}

TEST(Hdf5Errors, RaggedActions) {
  TempDir dir;
  const std::string path = dir.file("ragged.hdf5");
  write_d4rl_fixture(path, 5, "actions", [](FixtureWriter& w) { w.float32("actions", {4, 1}, {0, 0, 0, 0}); });
  expect_error([&] { read_d4rl(path); }, {path, "'actions'", "4 rows", "5", "ragged"});
}

TEST(Hdf5Errors, NanRowNamesKeyAndRow) {
  TempDir dir;
  const std::string path = dir.file("nan.hdf5");
  const double nan = std::numeric_limits<double>::quiet_NaN();
  write_d4rl_fixture(path, 5, "observations", [&](FixtureWriter& w) {
    w.float32("observations", {5, 2}, {0, 0, 1, 1, 2, 2, 3, nan, 4, 4});
  });
  expect_error([&] { read_d4rl(path); }, {path, "'observations'", "row 3", "column 1"});

  const std::string inf_path = dir.file("inf.hdf5");
  write_d4rl_fixture(inf_path, 3, "rewards", [&](FixtureWriter& w) {
    w.float64("rewards", {3}, {0, std::numeric_limits<double>::infinity(), 0});
  });
  expect_error([&] { read_d4rl(inf_path); }, {inf_path, "'rewards'", "row 1"});

  const std::string flag_path = dir.file("nan_flag.hdf5");
  write_d4rl_fixture(flag_path, 3, "terminals", [&](FixtureWriter& w) { w.float32("terminals", {3}, {0, 0, nan}); });
  expect_error([&] { read_d4rl(flag_path); }, {flag_path, "'terminals'", "row 2"});
}

TEST(Hdf5Errors, NonHdf5File) {
  TempDir dir;
  const std::string path = dir.file("notes.hdf5");
  std::ofstream(path) << "observations,actions\n1,2\n";
  expect_error([&] { read_d4rl(path); }, {path, "not an HDF5 file"});
  expect_error([&] { read_dataset(path); }, {path, "not an HDF5 file"});
  const std::string empty = dir.file("empty.hdf5");
  std::ofstream{empty};
  expect_error([&] { read_dataset(empty); }, {empty, "not an HDF5 file"});
}

TEST(Hdf5Errors, NonexistentFile) {
  TempDir dir;
  const std::string path = dir.file("nowhere/data.hdf5");
  expect_error([&] { read_d4rl(path); }, {path, "does not exist"});
  expect_error([&] { read_minari(path); }, {path, "does not exist"});
  expect_error([&] { read_dataset(path); }, {path, "does not exist"});
}

TEST(Hdf5Errors, UnknownLayoutListsTheKeysFound) {
  TempDir dir;
  const std::string path = dir.file("other.hdf5");
  {
    FixtureWriter w(path);
    w.float32("states", {2, 2}, {0, 0, 0, 0});
    w.float32("controls", {2, 1}, {0, 0});
  }
  expect_error([&] { read_dataset(path); }, {path, "unknown dataset layout", "'states'", "'controls'"});
  expect_error([&] { detect_layout(path); }, {path, "'states'"});
  const std::string empty = dir.file("empty.hdf5");
  { FixtureWriter w(empty); }
  expect_error([&] { read_dataset(empty); }, {empty, "empty file"});
}

TEST(Hdf5Errors, WrongRank) {
  TempDir dir;
  const std::string path = dir.file("images.hdf5");
  write_d4rl_fixture(path, 2, "observations",
                     [](FixtureWriter& w) { w.float32("observations", {2, 2, 2}, std::vector<double>(8, 0.0)); });
  expect_error([&] { read_d4rl(path); }, {path, "'observations'", "rank", "(2, 2, 2)"});

  const std::string flat = dir.file("flat_actions.hdf5");
  write_d4rl_fixture(flat, 2, "actions", [](FixtureWriter& w) { w.float32("actions", {2}, {0, 0}); });
  expect_error([&] { read_d4rl(flat); }, {flat, "'actions'", "rank", "(2,)"});

  const std::string wide = dir.file("wide_rewards.hdf5");
  write_d4rl_fixture(wide, 2, "rewards", [](FixtureWriter& w) { w.float32("rewards", {2, 2}, {0, 0, 0, 0}); });
  expect_error([&] { read_d4rl(wide); }, {wide, "'rewards'", "(2, 2)"});
}

TEST(Hdf5Errors, NonNumericType) {
  TempDir dir;
  const std::string path = dir.file("strings.hdf5");
  write_d4rl_fixture(path, 1, "actions", [](FixtureWriter& w) { w.string("actions", "left"); });
  expect_error([&] { read_d4rl(path); }, {path, "'actions'", "non-numeric", "string"});

  const std::string info_path = dir.file("string_info.hdf5");
  write_d4rl_fixture(info_path, 1, "", [](FixtureWriter& w) { w.string("infos/note", "hello"); });
  expect_error([&] { read_d4rl(info_path); }, {info_path, "'infos/note'", "non-numeric", "load_infos"});
  ReadOptions skip_infos;
  skip_infos.load_infos = false;
  EXPECT_EQ(read_d4rl(info_path, skip_infos).size(), 1);
}

TEST(Hdf5Errors, ObservationsGroupIsADictSpace) {
  TempDir dir;
  const std::string path = dir.file("dict.hdf5");
  write_d4rl_fixture(path, 2, "observations",
                     [](FixtureWriter& w) { w.float32("observations/position", {2, 2}, {0, 0, 0, 0}); });
  expect_error([&] { read_d4rl(path); }, {path, "'observations'", "group"});
  expect_error([&] { read_dataset(path); }, {path, "'observations'", "group"});
}

// A header may claim any shape: the reader refuses one it cannot hold before allocating for it,
// naming the file and the key, instead of ending in bad_alloc.
TEST(Hdf5Errors, AHeaderClaimingMoreThanMemoryHoldsIsRefusedByName) {
  TempDir dir;
  const std::string path = dir.file("huge.hdf5");
  const hsize_t rows = hsize_t{1} << 40;
  write_d4rl_fixture(path, 3, "observations",
                     [&](FixtureWriter& w) { w.claimed("observations", {rows, 4}, {1024, 4}, true); });
  expect_error([&] { read_dataset(path); },
               {path, "key 'observations'", "(1099511627776, 4)", "more than this machine's memory"});
}

TEST(Hdf5Errors, AShapeWhoseElementCountOverflowsIsRefusedByName) {
  TempDir dir;
  const std::string path = dir.file("overflow.hdf5");
  const hsize_t huge = hsize_t{1} << 40;
  write_d4rl_fixture(path, 3, "actions", [&](FixtureWriter& w) { w.claimed("actions", {huge, huge}, {1, 1}, true); });
  expect_error([&] { read_dataset(path); }, {path, "key 'actions'", "more values than can be addressed"});
}

TEST(Hdf5Read, ADatasetNeverWrittenReadsAsItsFillValue) {
  // Legal HDF5 (h5py's create_dataset without data): no storage, every value the fill value, 0.
  TempDir dir;
  const std::string path = dir.file("unwritten.hdf5");
  write_d4rl_fixture(path, 3, "observations", [&](FixtureWriter& w) { w.claimed("observations", {3, 2}); });
  const Dataset d = read_dataset(path);
  EXPECT_EQ(d.size(), 3);
  EXPECT_EQ(d.observations.values, std::vector<double>(6, 0.0));
}

TEST(Hdf5Errors, AFileCutShortIsRefusedByName) {
  TempDir dir;
  const std::string path = dir.file("cut.hdf5");
  write_d4rl(path, random_dataset(2000, Precision::Float64, false));
  fs::resize_file(path, fs::file_size(path) / 2);
  expect_error([&] { read_dataset(path); }, {path, "truncated"});
}

}  // namespace
}  // namespace fist

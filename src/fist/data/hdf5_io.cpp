#include "fist/data/hdf5_io.h"

#include <hdf5.h>
#include <nlohmann/json.hpp>

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <functional>
#include <limits>
#include <set>
#include <utility>
#include <vector>

#include "fist/common/atomic_file.h"
#include "fist/common/error.h"

namespace fist {
namespace {

constexpr hid_t kInvalidId = -1;

// Owns one HDF5 identifier and closes it with the matching H5?close.
class Handle {
 public:
  using Closer = herr_t (*)(hid_t);
  Handle() = default;
  Handle(hid_t id, Closer closer) : id_(id), closer_(closer) {}
  Handle(Handle&& other) noexcept : id_(std::exchange(other.id_, kInvalidId)), closer_(other.closer_) {}
  Handle& operator=(Handle&& other) noexcept {
    if (this != &other) {
      reset();
      id_ = std::exchange(other.id_, kInvalidId);
      closer_ = other.closer_;
    }
    return *this;
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  ~Handle() { reset(); }

  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }
  // Closes now and reports whether that worked: closing a file is where its data gets flushed.
  bool close() {
    const bool ok = id_ < 0 || closer_(id_) >= 0;
    id_ = kInvalidId;
    return ok;
  }

 private:
  void reset() {
    if (id_ >= 0 && closer_) closer_(id_);
    id_ = kInvalidId;
  }
  hid_t id_ = kInvalidId;
  Closer closer_ = nullptr;
};

// Turns off HDF5's automatic printing of its error stack for the lifetime of the object (we throw
// fist::Error instead), restoring whatever handler was installed before.
class QuietHdf5Errors {
 public:
  QuietHdf5Errors() {
    H5Eget_auto2(H5E_DEFAULT, &handler_, &client_data_);
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  }
  ~QuietHdf5Errors() { H5Eset_auto2(H5E_DEFAULT, handler_, client_data_); }
  QuietHdf5Errors(const QuietHdf5Errors&) = delete;
  QuietHdf5Errors& operator=(const QuietHdf5Errors&) = delete;

 private:
  H5E_auto2_t handler_ = nullptr;
  void* client_data_ = nullptr;
};

// The innermost description on HDF5's error stack (the root cause, e.g. "file signature not
// found"), then clears the stack so the next failure starts clean.
std::string hdf5_reason() {
  std::string reason;
  H5Ewalk2(
      H5E_DEFAULT, H5E_WALK_DOWNWARD,
      [](unsigned, const H5E_error2_t* entry, void* out) -> herr_t {
        if (entry->desc && *entry->desc) *static_cast<std::string*>(out) = entry->desc;
        return 0;
      },
      &reason);
  H5Eclear2(H5E_DEFAULT);
  return reason.empty() ? "unknown HDF5 error" : reason;
}

[[noreturn]] void fail_key(const std::string& path, const std::string& key, const std::string& what) {
  throw Error(path + ": key '" + key + "' " + what);
}

std::string shape_text(const std::vector<hsize_t>& shape) {
  std::string s = "(";
  for (size_t i = 0; i < shape.size(); ++i) {
    if (i) s += ", ";
    s += std::to_string(shape[i]);
  }
  return s + (shape.size() == 1 ? ",)" : ")");
}

std::string type_class_name(H5T_class_t cls) {
  switch (cls) {
    case H5T_INTEGER: return "integer";
    case H5T_FLOAT: return "float";
    case H5T_TIME: return "time";
    case H5T_STRING: return "string";
    case H5T_BITFIELD: return "bitfield";
    case H5T_OPAQUE: return "opaque";
    case H5T_COMPOUND: return "compound";
    case H5T_REFERENCE: return "reference";
    case H5T_ENUM: return "enum";
    case H5T_VLEN: return "variable-length";
    case H5T_ARRAY: return "array";
    default: return "unknown";
  }
}

// ---------------------------------------------------------------------------------------------
// Opening files and looking at their contents

Handle open_file(const std::string& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  if (ec && ec != std::errc::no_such_file_or_directory) throw Error(path + ": cannot access file (" + ec.message() + ")");
  if (!fs::exists(status)) throw Error(path + ": file does not exist");
  if (fs::is_directory(status)) throw Error(path + ": is a directory, not an HDF5 file");
  const htri_t is_hdf5 = H5Fis_hdf5(path.c_str());
  if (is_hdf5 < 0) throw Error(path + ": cannot read file (" + hdf5_reason() + ")");
  if (is_hdf5 == 0) throw Error(path + ": not an HDF5 file (no HDF5 signature found)");
  Handle file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (!file.valid()) throw Error(path + ": cannot open HDF5 file (" + hdf5_reason() + ")");
  return file;
}

enum class NodeKind { Missing, Dataset, Group, Other };

// What `name` (one path component) is inside the group `parent`; dangling links count as missing.
NodeKind node_kind(hid_t parent, const std::string& name) {
  if (H5Lexists(parent, name.c_str(), H5P_DEFAULT) <= 0 || H5Oexists_by_name(parent, name.c_str(), H5P_DEFAULT) <= 0) {
    H5Eclear2(H5E_DEFAULT);
    return NodeKind::Missing;
  }
  Handle object(H5Oopen(parent, name.c_str(), H5P_DEFAULT), H5Oclose);
  if (!object.valid()) {
    H5Eclear2(H5E_DEFAULT);
    return NodeKind::Missing;
  }
  switch (H5Iget_type(object.get())) {
    case H5I_DATASET: return NodeKind::Dataset;
    case H5I_GROUP: return NodeKind::Group;
    default: return NodeKind::Other;
  }
}

// Names of the links in a group, in name order.
std::vector<std::string> child_names(hid_t group, const std::string& path, const std::string& key) {
  H5G_info_t info;
  if (H5Gget_info(group, &info) < 0) fail_key(path, key, "cannot be listed (" + hdf5_reason() + ")");
  std::vector<std::string> names;
  names.reserve(info.nlinks);
  for (hsize_t i = 0; i < info.nlinks; ++i) {
    const ssize_t length =
        H5Lget_name_by_idx(group, ".", H5_INDEX_NAME, H5_ITER_INC, i, nullptr, 0, H5P_DEFAULT);
    if (length < 0) fail_key(path, key, "cannot be listed (" + hdf5_reason() + ")");
    std::vector<char> name(static_cast<size_t>(length) + 1, '\0');
    H5Lget_name_by_idx(group, ".", H5_INDEX_NAME, H5_ITER_INC, i, name.data(), name.size(), H5P_DEFAULT);
    names.emplace_back(name.data(), static_cast<size_t>(length));
  }
  return names;
}

Handle open_group(hid_t parent, const std::string& name, const std::string& path, const std::string& key) {
  Handle group(H5Gopen2(parent, name.c_str(), H5P_DEFAULT), H5Gclose);
  if (!group.valid()) fail_key(path, key, "cannot be opened as a group (" + hdf5_reason() + ")");
  return group;
}

// ---------------------------------------------------------------------------------------------
// Reading numeric arrays

struct NumericArray {
  std::vector<hsize_t> shape;
  std::vector<double> values;  // row-major
  H5T_class_t type_class = H5T_NO_CLASS;
  size_t type_size = 0;  // bytes per stored element
};

// Enums (h5py stores numpy bool as an int8 enum FALSE/TRUE) are read in their native form and
// decoded through their base integer type: HDF5 converts enum to enum, not enum to double.
void read_enum_values(hid_t dataset, hid_t file_type, NumericArray& out, const std::string& path,
                      const std::string& key) {
  Handle native(H5Tget_native_type(file_type, H5T_DIR_ASCEND), H5Tclose);
  if (!native.valid()) fail_key(path, key, "has an enum type HDF5 cannot convert (" + hdf5_reason() + ")");
  Handle base(H5Tget_super(native.get()), H5Tclose);
  if (!base.valid() || H5Tget_class(base.get()) != H5T_INTEGER)
    fail_key(path, key, "has an enum type without an integer base; expected a float, integer or bool type");
  const size_t size = H5Tget_size(native.get());
  const bool is_signed = H5Tget_sign(base.get()) == H5T_SGN_2;
  if (size != 1 && size != 2 && size != 4 && size != 8)
    fail_key(path, key, "has an enum type of unsupported size " + std::to_string(size));
  std::vector<unsigned char> raw(out.values.size() * size);
  if (!raw.empty() && H5Dread(dataset, native.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, raw.data()) < 0)
    fail_key(path, key, "cannot be read (" + hdf5_reason() + ")");
  auto decode = [&](auto signed_type, auto unsigned_type) {
    using S = decltype(signed_type);
    using U = decltype(unsigned_type);
    for (size_t i = 0; i < out.values.size(); ++i) {
      if (is_signed) {
        S v;
        std::memcpy(&v, raw.data() + i * size, size);
        out.values[i] = static_cast<double>(v);
      } else {
        U v;
        std::memcpy(&v, raw.data() + i * size, size);
        out.values[i] = static_cast<double>(v);
      }
    }
  };
  switch (size) {
    case 1: decode(int8_t{}, uint8_t{}); break;
    case 2: decode(int16_t{}, uint16_t{}); break;
    case 4: decode(int32_t{}, uint32_t{}); break;
    default: decode(int64_t{}, uint64_t{}); break;
  }
}

// This machine's physical memory in bytes (0 when unknown).
uint64_t physical_memory_bytes() {
  const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGE_SIZE);
  return pages > 0 && page > 0 ? static_cast<uint64_t>(pages) * static_cast<uint64_t>(page) : 0;
}

std::string gib_text(double bytes) {
  char text[64];
  std::snprintf(text, sizeof text, "%.3g GiB", bytes / (1024.0 * 1024.0 * 1024.0));
  return text;
}

// The number of elements `shape` claims, checked before anything is allocated for them: the
// product must not overflow and the values (read as float64) must fit in this machine's memory (a
// header can claim any shape; believing it ended in bad_alloc, or in a wrapped-around count). A
// file cut short is refused when it is opened: HDF5 compares its length with the one it records.
// A dataset whose data were never written is legal HDF5 and reads as its fill value.
size_t checked_element_count(const std::vector<hsize_t>& shape, const std::string& path, const std::string& key) {
  uint64_t count = 1;
  for (const hsize_t d : shape) {
    if (d != 0 && count > std::numeric_limits<uint64_t>::max() / sizeof(double) / d)
      fail_key(path, key, "claims shape " + shape_text(shape) + ", more values than can be addressed (a corrupt header?)");
    count *= d;
  }
  const double bytes = static_cast<double>(count) * sizeof(double);
  const uint64_t memory = physical_memory_bytes();
  if (memory > 0 && bytes > static_cast<double>(memory))
    fail_key(path, key, "claims shape " + shape_text(shape) + ": " + std::to_string(count) + " values, " +
                            gib_text(bytes) + " as float64, more than this machine's memory (" +
                            gib_text(static_cast<double>(memory)) + ")");
  return static_cast<size_t>(count);
}

// Reads dataset `name` of group `parent` as doubles; `key` is its full path for messages.
NumericArray read_numeric(hid_t parent, const std::string& name, const std::string& path, const std::string& key) {
  Handle dataset(H5Dopen2(parent, name.c_str(), H5P_DEFAULT), H5Dclose);
  if (!dataset.valid()) fail_key(path, key, "cannot be opened as a dataset (" + hdf5_reason() + ")");
  Handle type(H5Dget_type(dataset.get()), H5Tclose);
  Handle space(H5Dget_space(dataset.get()), H5Sclose);
  if (!type.valid() || !space.valid()) fail_key(path, key, "cannot be inspected (" + hdf5_reason() + ")");

  NumericArray out;
  out.type_class = H5Tget_class(type.get());
  out.type_size = H5Tget_size(type.get());
  if (out.type_class != H5T_FLOAT && out.type_class != H5T_INTEGER && out.type_class != H5T_ENUM)
    fail_key(path, key,
             "has non-numeric type (" + type_class_name(out.type_class) + "); expected a float, integer or bool type");
  if (H5Sget_simple_extent_type(space.get()) == H5S_NULL) fail_key(path, key, "holds no data (null dataspace)");
  const int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank < 0) fail_key(path, key, "has an unreadable shape (" + hdf5_reason() + ")");
  out.shape.resize(static_cast<size_t>(rank));
  if (rank > 0) H5Sget_simple_extent_dims(space.get(), out.shape.data(), nullptr);
  out.values.resize(checked_element_count(out.shape, path, key));
  const size_t count = out.values.size();

  if (out.type_class == H5T_ENUM) {
    read_enum_values(dataset.get(), type.get(), out, path, key);
  } else if (count > 0 &&
             H5Dread(dataset.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.values.data()) < 0) {
    fail_key(path, key, "cannot be read (" + hdf5_reason() + ")");
  }
  return out;
}

// float32 (and smaller) storage -> Float32; float64, and integers too wide for a float, -> Float64.
Precision precision_of(const NumericArray& a) {
  if (a.type_class == H5T_FLOAT) return a.type_size <= 4 ? Precision::Float32 : Precision::Float64;
  return a.type_size <= 2 ? Precision::Float32 : Precision::Float64;
}

// An (N x C) array. `allow_vector` accepts shape (N) as one column (Minari stores Discrete spaces so).
Array2D to_matrix(NumericArray&& a, bool allow_vector, const std::string& path, const std::string& key,
                  const std::string& expected) {
  Array2D m;
  if (a.shape.size() == 2) {
    m.rows = static_cast<int64_t>(a.shape[0]);
    m.cols = static_cast<int64_t>(a.shape[1]);
  } else if (a.shape.size() == 1 && allow_vector) {
    m.rows = static_cast<int64_t>(a.shape[0]);
    m.cols = 1;
  } else {
    fail_key(path, key,
             "has the wrong rank: expected " + expected + ", got " + std::to_string(a.shape.size()) +
                 "-D shape " + shape_text(a.shape));
  }
  m.values = std::move(a.values);
  return m;
}

// A per-row scalar: shape (N), or (N, 1) as D4RL sometimes stores it.
std::vector<double> to_column(NumericArray&& a, const std::string& path, const std::string& key) {
  const bool is_column = a.shape.size() == 1 || (a.shape.size() == 2 && a.shape[1] == 1);
  if (!is_column) fail_key(path, key, "has shape " + shape_text(a.shape) + "; expected (N,) or (N, 1)");
  return std::move(a.values);
}

// Episode flags: any nonzero value means set. NaN is refused: it is corruption, not a flag.
std::vector<uint8_t> to_flags(std::vector<double>&& values, const std::string& path, const std::string& key) {
  std::vector<uint8_t> flags(values.size());
  for (size_t i = 0; i < values.size(); ++i) {
    if (std::isnan(values[i])) fail_key(path, key, "has a NaN flag at row " + std::to_string(i));
    flags[i] = values[i] != 0.0 ? 1 : 0;
  }
  return flags;
}

std::vector<uint8_t> read_flags(hid_t parent, const std::string& name, const std::string& path,
                                const std::string& key) {
  return to_flags(to_column(read_numeric(parent, name, path, key), path, key), path, key);
}

// Reads every dataset under an infos group into `out`, nested groups becoming "outer/inner" names.
void read_info_group(hid_t group, const std::string& group_key, const std::string& name_prefix,
                     const std::string& path, std::map<std::string, Array2D>& out) {
  for (const std::string& child : child_names(group, path, group_key)) {
    const std::string key = group_key + "/" + child;
    switch (node_kind(group, child)) {
      case NodeKind::Dataset: {
        NumericArray a;
        try {
          a = read_numeric(group, child, path, key);
        } catch (const Error& e) {
          throw Error(std::string(e.what()) + " (infos can be skipped: ReadOptions::load_infos = false, or --no-infos)");
        }
        out[name_prefix + child] = to_matrix(std::move(a), true, path, key, "1-D (N,) or 2-D (N, C)");
        break;
      }
      case NodeKind::Group: {
        Handle sub = open_group(group, child, path, key);
        read_info_group(sub.get(), key, name_prefix + child + "/", path, out);
        break;
      }
      default: break;  // dangling links, named datatypes: nothing to load
    }
  }
}

// Requires `name` in `parent` to be a dataset; the message says what was found instead.
void require_dataset(hid_t parent, const std::string& name, const std::string& path, const std::string& key,
                     const std::string& what_if_group) {
  switch (node_kind(parent, name)) {
    case NodeKind::Dataset: return;
    case NodeKind::Missing: throw Error(path + ": missing key '" + key + "'");
    case NodeKind::Group: fail_key(path, key, "is a group, not a dataset (" + what_if_group + ")");
    default: fail_key(path, key, "is not a dataset");
  }
}

// ---------------------------------------------------------------------------------------------
// D4RL

Dataset read_d4rl_file(hid_t file, const std::string& path, const ReadOptions& options) {
  Dataset data;
  require_dataset(file, "observations", path, "observations",
                  "dict observation spaces are not supported; flatten them into one array");
  NumericArray observations = read_numeric(file, "observations", path, "observations");
  data.precision = precision_of(observations);
  data.observations = to_matrix(std::move(observations), false, path, "observations", "2-D (N, S)");

  require_dataset(file, "actions", path, "actions", "dict action spaces are not supported");
  data.actions = to_matrix(read_numeric(file, "actions", path, "actions"), false, path, "actions", "2-D (N, A)");

  require_dataset(file, "rewards", path, "rewards", "expected one reward per row");
  data.rewards = to_column(read_numeric(file, "rewards", path, "rewards"), path, "rewards");

  require_dataset(file, "terminals", path, "terminals", "expected one flag per row");
  data.terminals = read_flags(file, "terminals", path, "terminals");

  // Some published files (older D4RL versions) have no timeouts: no episode was cut.
  if (node_kind(file, "timeouts") == NodeKind::Missing) {
    data.timeouts.assign(static_cast<size_t>(data.observations.rows), 0);
  } else {
    require_dataset(file, "timeouts", path, "timeouts", "expected one flag per row");
    data.timeouts = read_flags(file, "timeouts", path, "timeouts");
  }

  if (options.load_infos) {
    const NodeKind infos = node_kind(file, "infos");
    if (infos == NodeKind::Group) {
      Handle group = open_group(file, "infos", path, "infos");
      read_info_group(group.get(), "infos", "", path, data.infos);
    } else if (infos != NodeKind::Missing) {
      fail_key(path, "infos", "is not a group; expected infos/<name> datasets");
    }
  }

  // fist's own files keep each episode's final observation (what a Minari episode needs).
  if (node_kind(file, "final_observations") != NodeKind::Missing) {
    require_dataset(file, "final_observations", path, "final_observations", "expected one row per episode");
    data.final_observations = to_matrix(read_numeric(file, "final_observations", path, "final_observations"), false, path,
                                        "final_observations", "2-D (episodes, S)");
  }

  if (data.observations.rows == 0) fail_key(path, "observations", "holds no rows");
  data.validate(path);
  return data;
}

// ---------------------------------------------------------------------------------------------
// Minari

struct EpisodeGroup {
  int64_t id;
  std::string name;
};

// episode_<id> groups in numeric id order (episode_10 after episode_9, unlike name order).
std::vector<EpisodeGroup> episode_groups(hid_t file, const std::string& path) {
  std::vector<EpisodeGroup> episodes;
  const std::string prefix = "episode_";
  for (const std::string& name : child_names(file, path, "/")) {
    if (name.rfind(prefix, 0) != 0) continue;
    const std::string digits = name.substr(prefix.size());
    const bool numeric = !digits.empty() && digits.size() <= 18 &&
                         std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; });
    if (!numeric) fail_key(path, name, "does not end in a numeric episode id");
    if (node_kind(file, name) != NodeKind::Group) fail_key(path, name, "is not a group; Minari episodes are groups");
    episodes.push_back({std::stoll(digits), name});
  }
  std::sort(episodes.begin(), episodes.end(), [](const EpisodeGroup& a, const EpisodeGroup& b) {
    return a.id != b.id ? a.id < b.id : a.name < b.name;
  });
  return episodes;
}

// ---- dictionary observations ----

// The datasets under `group`, nested groups giving names like "desired_goal/kettle", in name order.
void list_leaves(hid_t group, const std::string& prefix, const std::string& path, const std::string& key,
                 std::vector<std::string>& out) {
  for (const std::string& child : child_names(group, path, key)) {
    const std::string name = prefix.empty() ? child : prefix + "/" + child;
    switch (node_kind(group, child)) {
      case NodeKind::Dataset: out.push_back(name); break;
      case NodeKind::Group: {
        Handle sub = open_group(group, child, path, key + "/" + child);
        list_leaves(sub.get(), name, path, key + "/" + child, out);
        break;
      }
      default: break;
    }
  }
}

std::string joined(const std::vector<std::string>& names) {
  std::string text;
  for (const auto& n : names) text += (text.empty() ? "'" : ", '") + n + "'";
  return text;
}

// The leaves a chosen key stands for: itself, or every leaf under it when it names a group.
std::vector<std::string> leaves_of_key(const std::string& chosen, const std::vector<std::string>& leaves) {
  std::vector<std::string> out;
  for (const auto& leaf : leaves)
    if (leaf == chosen || leaf.rfind(chosen + "/", 0) == 0) out.push_back(leaf);
  return out;
}

// A (T+1, ...) observation leaf as (T+1, C): trailing dimensions are flattened row-major.
Array2D observation_leaf(NumericArray&& a, const std::string& path, const std::string& key) {
  if (a.shape.empty()) fail_key(path, key, "is a scalar; expected one row per observation");
  Array2D m;
  m.rows = static_cast<int64_t>(a.shape[0]);
  m.cols = 1;
  for (size_t i = 1; i < a.shape.size(); ++i) m.cols *= static_cast<int64_t>(a.shape[i]);
  m.values = std::move(a.values);
  return m;
}

// What the file-level reading knows before the episodes: the keys to flatten observations from.
struct MinariPlan {
  std::vector<std::string> chosen_keys;  // as given or defaulted; resolved per file from the first episode
  bool user_keys = false;                // chosen_keys came from ReadOptions
  std::vector<std::string> metadata_keys;  // fist_observation_keys from metadata.json (the writer's order)
  std::string dataset_id;
  bool resolved = false;
  std::vector<std::string> leaves;       // the leaves the chosen keys stand for, in column order
  std::vector<size_t> leaves_per_key;    // how many of them each chosen key stands for
};

// Fixes the leaves to read from the first episode's observation group.
void resolve_observation_keys(hid_t observations, const std::string& group_key, const std::string& path,
                              MinariPlan& plan) {
  std::vector<std::string> all;
  list_leaves(observations, "", path, group_key, all);
  if (all.empty()) fail_key(path, group_key, "is an empty group; expected observation datasets");
  std::vector<std::string> top;
  for (const std::string& child : child_names(observations, path, group_key)) top.push_back(child);
  std::vector<std::string> keys = plan.chosen_keys;
  if (keys.empty()) keys = plan.metadata_keys;
  if (keys.empty()) keys = default_observation_keys(top, plan.dataset_id);
  std::set<std::string> seen;
  for (const std::string& key : keys) {
    const std::vector<std::string> leaves = leaves_of_key(key, all);
    if (leaves.empty())
      throw Error(path + ": observation key '" + key + "' is not in '" + group_key + "'; it holds " + joined(all) +
                  " (choose with --observation-keys K1,K2 or observation_keys=[...])");
    for (const auto& leaf : leaves)
      if (!seen.insert(leaf).second)
        throw Error(path + ": observation key '" + key + "' repeats '" + leaf + "', chosen already");
    plan.leaves.insert(plan.leaves.end(), leaves.begin(), leaves.end());
    plan.leaves_per_key.push_back(leaves.size());
  }
  plan.chosen_keys = keys;
  plan.resolved = true;
}

// Reads the observations of one episode (T+1 rows) from a dataset or, for a dictionary
// observation, from the plan's leaves side by side.
Array2D read_episode_observations(hid_t episode, const std::string& episode_key, const std::string& path,
                                  int64_t steps, MinariPlan& plan, Precision* precision,
                                  std::vector<ObservationPart>* parts) {
  const std::string key = episode_key + "/observations";
  auto check_rows = [&](const Array2D& a, const std::string& leaf_key) {
    if (a.rows != steps + 1)
      fail_key(path, leaf_key,
               "has " + std::to_string(a.rows) + " rows; expected " + std::to_string(steps + 1) + " (one more than the " +
                   std::to_string(steps) + " actions: Minari stores the final observation)");
  };
  const NodeKind kind = node_kind(episode, "observations");
  if (kind == NodeKind::Missing) throw Error(path + ": missing key '" + key + "'");
  if (kind == NodeKind::Dataset) {
    if (plan.user_keys)
      fail_key(path, key, "is one array, not a dictionary observation: observation keys do not apply");
    NumericArray a = read_numeric(episode, "observations", path, key);
    *precision = precision_of(a);
    Array2D m = to_matrix(std::move(a), true, path, key, "1-D (T+1,) or 2-D (T+1, S)");
    check_rows(m, key);
    parts->clear();
    return m;
  }
  if (kind != NodeKind::Group) fail_key(path, key, "is neither a dataset nor a group");
  Handle group = open_group(episode, "observations", path, key);
  if (!plan.resolved) resolve_observation_keys(group.get(), key, path, plan);
  std::vector<Array2D> columns;
  *precision = Precision::Float32;
  for (const std::string& leaf : plan.leaves) {
    const std::string leaf_key = key + "/" + leaf;
    if (node_kind(group.get(), leaf) != NodeKind::Dataset)
      throw Error(path + ": missing key '" + leaf_key + "' (earlier episodes have it)");
    NumericArray a = read_numeric(group.get(), leaf, path, leaf_key);
    if (precision_of(a) == Precision::Float64) *precision = Precision::Float64;
    columns.push_back(observation_leaf(std::move(a), path, leaf_key));
    check_rows(columns.back(), leaf_key);
  }
  // Widths per chosen key, in the order chosen.
  parts->clear();
  size_t next = 0;
  for (size_t k = 0; k < plan.chosen_keys.size(); ++k) {
    parts->push_back({plan.chosen_keys[k], 0});
    for (size_t n = plan.leaves_per_key[k]; n > 0; --n) parts->back().columns += columns[next++].cols;
  }
  int64_t width = 0;
  for (const auto& c : columns) width += c.cols;
  Array2D m(steps + 1, width);
  for (int64_t t = 0; t <= steps; ++t) {
    double* out = m.row(t);
    for (const auto& c : columns) out = std::copy_n(c.row(t), c.cols, out);
  }
  return m;
}

// One episode as flat rows (final observation kept aside, last row ending the episode).
Dataset read_minari_episode(hid_t episode, const std::string& episode_key, const std::string& path,
                            const ReadOptions& options, MinariPlan& plan, Precision* observation_precision) {
  auto key_of = [&](const std::string& name) { return episode_key + "/" + name; };
  Dataset ep;

  require_dataset(episode, "actions", path, key_of("actions"),
                  "dict or tuple action spaces are not supported; flatten them into one array");
  ep.actions = to_matrix(read_numeric(episode, "actions", path, key_of("actions")), true, path, key_of("actions"),
                         "1-D (T,) or 2-D (T, A)");
  const int64_t steps = ep.actions.rows;

  ep.observations = read_episode_observations(episode, episode_key, path, steps, plan, observation_precision,
                                              &ep.observation_keys);
  if (steps > 0) {
    ep.final_observations = Array2D(1, ep.observations.cols);
    std::copy_n(ep.observations.row(steps), ep.observations.cols, ep.final_observations.row(0));
  }
  ep.observations.rows = steps;
  ep.observations.values.resize(static_cast<size_t>(steps * ep.observations.cols));

  require_dataset(episode, "rewards", path, key_of("rewards"), "expected one reward per step");
  ep.rewards = to_column(read_numeric(episode, "rewards", path, key_of("rewards")), path, key_of("rewards"));
  require_dataset(episode, "terminations", path, key_of("terminations"), "expected one flag per step");
  ep.terminals = read_flags(episode, "terminations", path, key_of("terminations"));
  require_dataset(episode, "truncations", path, key_of("truncations"), "expected one flag per step");
  ep.timeouts = read_flags(episode, "truncations", path, key_of("truncations"));

  if (options.load_infos && node_kind(episode, "infos") == NodeKind::Group) {
    Handle group = open_group(episode, "infos", path, key_of("infos"));
    read_info_group(group.get(), key_of("infos"), "", path, ep.infos);
    // Minari records an info at reset and after every step (T+1); keep the ones paired with rows.
    for (auto& [name, info] : ep.infos) {
      if (info.rows == steps + 1) {
        info.rows = steps;
        info.values.resize(static_cast<size_t>(steps * info.cols));
      } else if (info.rows != steps) {
        fail_key(path, key_of("infos/" + name),
                 "has " + std::to_string(info.rows) + " rows; expected " + std::to_string(steps) + " or " +
                     std::to_string(steps + 1));
      }
    }
  }

  if (steps > 0 && !ep.terminals.back()) ep.timeouts.back() = 1;
  ep.validate(path + ": " + episode_key);
  return ep;
}

void append_rows(Array2D& dst, const Array2D& src) {
  dst.values.insert(dst.values.end(), src.values.begin(), src.values.end());
  dst.rows += src.rows;
}

// ---- metadata.json ----

// Python's json module writes infinite floats as Infinity and -Infinity (Minari's Box bounds) and
// NaN as NaN; JSON has no such numbers. The bounds are not needed here, so they read as null.
std::string python_json_to_json(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  bool in_string = false;
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      out += c;
      if (c == '\\' && i + 1 < text.size()) out += text[++i];
      else if (c == '"') in_string = false;
    } else if (c == '"') {
      in_string = true;
      out += c;
    } else if (text.compare(i, 9, "-Infinity") == 0) {
      out += "null";
      i += 8;
    } else if (text.compare(i, 8, "Infinity") == 0) {
      out += "null";
      i += 7;
    } else if (text.compare(i, 3, "NaN") == 0) {
      out += "null";
      i += 2;
    } else {
      out += c;
    }
  }
  return out;
}

nlohmann::json parse_python_json(const std::string& text, const std::string& where) {
  try {
    return nlohmann::json::parse(python_json_to_json(text));
  } catch (const nlohmann::json::exception& e) {
    throw Error(where + ": not valid JSON (" + std::string(e.what()) + ")");
  }
}

// metadata.json beside main_data.hdf5 (Minari's layout), or one folder up; empty when neither exists.
std::string minari_metadata_path(const std::string& hdf5_path) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::path(hdf5_path).parent_path();
  std::error_code ec;
  for (const fs::path& candidate : {dir / "metadata.json", dir.parent_path() / "metadata.json"})
    if (fs::is_regular_file(candidate, ec)) return candidate.string();
  return "";
}

// A Gymnasium space as Minari serialises it (a JSON string, or an object).
nlohmann::json space_of(const nlohmann::json& metadata, const std::string& key, const std::string& where) {
  if (!metadata.contains(key)) return nullptr;
  const nlohmann::json& value = metadata[key];
  nlohmann::json space = value.is_string() ? parse_python_json(value.get<std::string>(), where + ": key '" + key + "'") : value;
  if (!space.is_object() || !space.contains("type") || !space["type"].is_string())
    throw Error(where + ": key '" + key + "' is not a serialised space (an object with a 'type')");
  return space;
}

// How many columns a flat reading of `space` has; -1 for a type whose width is not known here.
int64_t space_columns(const nlohmann::json& space, const std::string& where) {
  const std::string type = space["type"].get<std::string>();
  if (type == "Discrete") return 1;
  if (type == "Box" || type == "MultiDiscrete" || type == "MultiBinary") {
    const char* shape_key = type == "Box" ? "shape" : type == "MultiDiscrete" ? "nvec" : "n";
    if (!space.contains(shape_key)) throw Error(where + ": a " + type + " space without '" + shape_key + "'");
    const nlohmann::json& shape = space[shape_key];
    if (type == "MultiDiscrete") return shape.is_array() ? static_cast<int64_t>(shape.size()) : -1;
    if (shape.is_number_integer()) return shape.get<int64_t>();
    if (!shape.is_array()) throw Error(where + ": the " + type + " space's '" + shape_key + "' is not a list");
    int64_t n = 1;
    for (const auto& d : shape) {
      if (!d.is_number_integer()) throw Error(where + ": the " + type + " space's '" + shape_key + "' holds a non-integer");
      n *= d.get<int64_t>();
    }
    return n;
  }
  return -1;
}

// The subspace of a Dict space at "a/b"; null when absent.
nlohmann::json subspace_at(const nlohmann::json& space, const std::string& key) {
  nlohmann::json current = space;
  size_t begin = 0;
  while (begin <= key.size()) {
    const size_t slash = key.find('/', begin);
    const std::string name = key.substr(begin, slash == std::string::npos ? std::string::npos : slash - begin);
    if (!current.is_object() || current.value("type", "") != "Dict" || !current.contains("subspaces") ||
        !current["subspaces"].contains(name))
      return nullptr;
    current = current["subspaces"][name];
    if (slash == std::string::npos) break;
    begin = slash + 1;
  }
  return current;
}

int64_t width_of_space_key(const nlohmann::json& space, const std::string& key, const std::string& where) {
  const nlohmann::json sub = subspace_at(space, key);
  if (sub.is_null()) return -2;
  if (sub.value("type", "") == "Dict") {
    int64_t n = 0;
    for (const auto& [name, inner] : sub["subspaces"].items()) {
      const int64_t w = width_of_space_key(sub, name, where);
      if (w < 0) return w;
      n += w;
    }
    return n;
  }
  return space_columns(sub, where);
}

struct MinariMetadata {
  std::string path;  // empty: no metadata.json
  nlohmann::json json;
};

MinariMetadata read_minari_metadata(const std::string& hdf5_path) {
  MinariMetadata m;
  m.path = minari_metadata_path(hdf5_path);
  if (m.path.empty()) return m;
  m.json = parse_python_json(read_text_file(m.path), m.path);
  if (!m.json.is_object()) throw Error(m.path + ": expected a JSON object (Minari's dataset metadata)");
  if (m.json.contains("data_format") && m.json["data_format"] != "hdf5")
    throw Error(m.path + ": key 'data_format' is " + m.json["data_format"].dump() +
                "; only Minari's \"hdf5\" storage is read");
  if (m.json.contains("dataset_id") && !m.json["dataset_id"].is_string())
    throw Error(m.path + ": key 'dataset_id' is not a string");
  return m;
}

// Checks the file against what metadata.json says: episode and step counts, the spaces' widths.
void check_against_metadata(const MinariMetadata& m, const Dataset& data, int64_t episodes, int64_t steps,
                            const std::string& hdf5_path) {
  if (m.path.empty()) return;
  const std::string& where = m.path;
  auto check_count = [&](const char* key, int64_t actual, const std::string& what) {
    if (!m.json.contains(key)) return;
    if (!m.json[key].is_number_integer())
      throw Error(where + ": key '" + key + "' is not an integer");
    if (m.json[key].get<int64_t>() != actual)
      throw Error(where + ": key '" + key + "' says " + m.json[key].dump() + " but " + hdf5_path + " holds " +
                  std::to_string(actual) + " " + what);
  };
  check_count("total_episodes", episodes, "episodes");
  check_count("total_steps", steps, "steps");
  const nlohmann::json actions = space_of(m.json, "action_space", where);
  if (!actions.is_null()) {
    const int64_t w = space_columns(actions, where + ": action_space");
    if (w >= 0 && w != data.action_dim())
      throw Error(where + ": key 'action_space' is " + std::to_string(w) + " wide but " + hdf5_path + "'s actions have " +
                  std::to_string(data.action_dim()) + " columns");
  }
  const nlohmann::json observations = space_of(m.json, "observation_space", where);
  if (observations.is_null()) return;
  const bool dict_space = observations["type"] == "Dict";
  if (data.observation_keys.empty()) {
    if (dict_space)
      throw Error(where + ": key 'observation_space' is a Dict but " + hdf5_path + " stores observations as one array");
    const int64_t w = space_columns(observations, where + ": observation_space");
    if (w >= 0 && w != data.observation_dim())
      throw Error(where + ": key 'observation_space' is " + std::to_string(w) + " wide but " + hdf5_path +
                  "'s observations have " + std::to_string(data.observation_dim()) + " columns");
    return;
  }
  if (!dict_space)
    throw Error(where + ": key 'observation_space' is a " + observations["type"].get<std::string>() + " but " + hdf5_path +
                " stores dictionary observations");
  for (const auto& part : data.observation_keys) {
    const int64_t w = width_of_space_key(observations, part.key, where + ": observation_space");
    if (w == -2)
      throw Error(where + ": key 'observation_space' has no subspace '" + part.key + "', which " + hdf5_path + " holds");
    if (w >= 0 && w != part.columns)
      throw Error(where + ": key 'observation_space' makes '" + part.key + "' " + std::to_string(w) + " wide but " +
                  hdf5_path + " holds " + std::to_string(part.columns) + " columns there");
  }
}

Dataset read_minari_file(hid_t file, const std::string& path, const ReadOptions& options) {
  const std::vector<EpisodeGroup> groups = episode_groups(file, path);
  if (groups.empty()) throw Error(path + ": no 'episode_<id>' groups found (not a Minari file?)");
  const MinariMetadata metadata = read_minari_metadata(path);

  MinariPlan plan;
  plan.chosen_keys = options.observation_keys;
  plan.user_keys = !options.observation_keys.empty();
  if (!metadata.path.empty()) {
    plan.dataset_id = metadata.json.value("dataset_id", "");
    if (metadata.json.contains("fist_observation_keys")) {
      const auto& keys = metadata.json["fist_observation_keys"];
      if (!keys.is_array()) throw Error(metadata.path + ": key 'fist_observation_keys' is not a list of keys");
      for (const auto& k : keys) {
        if (!k.is_string()) throw Error(metadata.path + ": key 'fist_observation_keys' holds a non-string");
        plan.metadata_keys.push_back(k.get<std::string>());
      }
    }
  }

  Dataset data;
  bool first = true;
  int64_t steps = 0;
  for (const EpisodeGroup& group : groups) {
    Handle handle = open_group(file, group.name, path, group.name);
    Precision precision = Precision::Float32;
    Dataset ep = read_minari_episode(handle.get(), group.name, path, options, plan, &precision);
    steps += ep.size();
    if (first) {
      // The first episode fixes the widths every later episode must match.
      data.precision = precision;
      data.observations = Array2D(0, ep.observation_dim());
      data.final_observations = Array2D(0, ep.observation_dim());
      data.actions = Array2D(0, ep.action_dim());
      data.observation_keys = ep.observation_keys;
      for (const auto& [name, info] : ep.infos) data.infos[name] = Array2D(0, info.cols);
      first = false;
    }
    auto check_width = [&](const std::string& key, int64_t expected, int64_t got) {
      if (expected != got)
        fail_key(path, group.name + "/" + key,
                 "has " + std::to_string(got) + " columns but earlier episodes have " + std::to_string(expected));
    };
    check_width("actions", data.action_dim(), ep.action_dim());
    for (size_t k = 0; k < data.observation_keys.size(); ++k)
      check_width("observations/" + data.observation_keys[k].key, data.observation_keys[k].columns,
                  ep.observation_keys[k].columns);
    check_width("observations", data.observation_dim(), ep.observation_dim());
    if (precision == Precision::Float64) data.precision = Precision::Float64;
    for (const auto& [name, info] : data.infos) {
      auto it = ep.infos.find(name);
      if (it == ep.infos.end()) throw Error(path + ": missing key '" + group.name + "/infos/" + name + "' (earlier episodes have it)");
      check_width("infos/" + name, info.cols, it->second.cols);
    }
    for (const auto& [name, info] : ep.infos)
      if (!data.infos.count(name))
        fail_key(path, group.name + "/infos/" + name, "is not present in earlier episodes");

    append_rows(data.observations, ep.observations);
    append_rows(data.final_observations, ep.final_observations);
    append_rows(data.actions, ep.actions);
    for (auto& [name, info] : data.infos) append_rows(info, ep.infos.at(name));
    data.rewards.insert(data.rewards.end(), ep.rewards.begin(), ep.rewards.end());
    data.terminals.insert(data.terminals.end(), ep.terminals.begin(), ep.terminals.end());
    data.timeouts.insert(data.timeouts.end(), ep.timeouts.begin(), ep.timeouts.end());
  }
  if (data.size() == 0) throw Error(path + ": the Minari episodes hold no steps");
  data.dataset_id = plan.dataset_id;
  check_against_metadata(metadata, data, static_cast<int64_t>(groups.size()), steps, path);
  data.validate(path);
  return data;
}

// ---------------------------------------------------------------------------------------------
// Layout detection

DatasetLayout detect_layout_of(hid_t file, const std::string& path) {
  switch (node_kind(file, "observations")) {
    case NodeKind::Dataset: return DatasetLayout::D4RL;
    case NodeKind::Group:
      fail_key(path, "observations", "is a group (a dict observation space); only flat array observations are supported");
    default: break;
  }
  const std::vector<std::string> names = child_names(file, path, "/");
  for (const std::string& name : names)
    if (name.rfind("episode_", 0) == 0 && node_kind(file, name) == NodeKind::Group) return DatasetLayout::Minari;
  // Other D4RL keys without observations: a broken D4RL file, and read_d4rl says what is missing.
  for (const char* key : {"actions", "rewards", "terminals"})
    if (node_kind(file, key) == NodeKind::Dataset) return DatasetLayout::D4RL;
  std::string found;
  const size_t shown = std::min<size_t>(names.size(), 20);
  for (size_t i = 0; i < shown; ++i) found += (i ? ", '" : "'") + names[i] + "'";
  if (names.size() > shown) found += ", ... (" + std::to_string(names.size()) + " in all)";
  throw Error(path +
              ": unknown dataset layout: expected a top-level 'observations' dataset (D4RL) or "
              "'episode_<id>' groups (Minari); found " +
              (names.empty() ? std::string("an empty file") : "top-level keys " + found));
}

// ---------------------------------------------------------------------------------------------
// Writing

constexpr size_t kChunkBytes = 512 * 1024;  // below HDF5's default 1 MiB chunk cache

// `extendable`: the first dimension may grow later (chunked, unlimited), as Minari's own datasets do.
void write_array(hid_t file, const std::string& key, const std::vector<hsize_t>& dims, hid_t file_type,
                 hid_t memory_type, const void* values, size_t element_size, const WriteOptions& options,
                 const std::string& path, bool extendable = false) {
  auto check = [&](bool ok, const std::string& what) {
    if (!ok) fail_key(path, key, "cannot be written: " + what + " (" + hdf5_reason() + ")");
  };
  std::vector<hsize_t> max_dims = dims;
  if (extendable) max_dims[0] = H5S_UNLIMITED;
  Handle space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), max_dims.data()), H5Sclose);
  check(space.valid(), "dataspace");
  Handle link_props(H5Pcreate(H5P_LINK_CREATE), H5Pclose);
  check(link_props.valid() && H5Pset_create_intermediate_group(link_props.get(), 1) >= 0, "link properties");
  Handle create_props(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
  check(create_props.valid(), "creation properties");

  size_t count = 1, row_elements = 1;
  for (size_t i = 0; i < dims.size(); ++i) {
    count *= static_cast<size_t>(dims[i]);
    if (i > 0) row_elements *= static_cast<size_t>(dims[i]);
  }
  // HDF5 refuses zero-sized chunks, so empty arrays are stored contiguous unless they must grow.
  if ((options.gzip && count > 0) || extendable) {
    std::vector<hsize_t> chunk = dims;
    for (hsize_t& c : chunk) c = std::max<hsize_t>(c, 1);
    const size_t row_bytes = std::max<size_t>(row_elements * element_size, 1);
    chunk[0] = static_cast<hsize_t>(
        std::clamp<size_t>(kChunkBytes / row_bytes, 1, std::max<size_t>(static_cast<size_t>(dims[0]), 1)));
    check(H5Pset_chunk(create_props.get(), static_cast<int>(chunk.size()), chunk.data()) >= 0, "chunking");
    if (options.gzip) {
      // Shuffling bytes first lets deflate find the repetition in float exponents.
      check(H5Pset_shuffle(create_props.get()) >= 0, "shuffle filter");
      check(H5Pset_deflate(create_props.get(), static_cast<unsigned>(options.gzip_level)) >= 0, "gzip filter");
    }
  }
  Handle dataset(H5Dcreate2(file, key.c_str(), file_type, space.get(), link_props.get(), create_props.get(), H5P_DEFAULT),
                 H5Dclose);
  check(dataset.valid(), "create");
  if (count > 0) check(H5Dwrite(dataset.get(), memory_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, values) >= 0, "write");
  check(dataset.close(), "close");
}

// How an array of reals is stored when the dataset's precision is float32.
enum class Narrowing {
  Round,          // observations and actions: the precision is the user's declared choice
  KeepIfLossy,    // rewards and infos: published D4RL files mix float32 observations with
                  // float64 infos, so an array float32 cannot hold exactly is kept as float64
};

void write_reals(hid_t file, const std::string& key, const std::vector<hsize_t>& dims, const std::vector<double>& values,
                 Precision precision, Narrowing narrowing, const WriteOptions& options, const std::string& path,
                 int64_t cols, bool extendable = false) {
  auto write_float64 = [&] {
    write_array(file, key, dims, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, values.data(), sizeof(double), options, path,
                extendable);
  };
  if (precision == Precision::Float64) return write_float64();
  std::vector<float> narrowed(values.size());
  for (size_t i = 0; i < values.size(); ++i) {
    narrowed[i] = static_cast<float>(values[i]);
    if (narrowing == Narrowing::KeepIfLossy && static_cast<double>(narrowed[i]) != values[i]) return write_float64();
    if (std::isinf(narrowed[i]) && !std::isinf(values[i]))
      fail_key(path, key,
               "value " + std::to_string(values[i]) + " at row " + std::to_string(static_cast<int64_t>(i) / cols) +
                   " does not fit in float32; write with Precision::Float64");
  }
  write_array(file, key, dims, H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, narrowed.data(), sizeof(float), options, path,
              extendable);
}

// h5py's representation of numpy bool, so Python readers get bool arrays as from D4RL's own files.
Handle make_bool_type() {
  Handle type(H5Tenum_create(H5T_NATIVE_INT8), H5Tclose);
  if (!type.valid()) throw Error("cannot create the HDF5 bool type (" + hdf5_reason() + ")");
  const int8_t no = 0, yes = 1;
  if (H5Tenum_insert(type.get(), "FALSE", &no) < 0 || H5Tenum_insert(type.get(), "TRUE", &yes) < 0)
    throw Error("cannot create the HDF5 bool type (" + hdf5_reason() + ")");
  return type;
}

// ---- the Minari layout ----

void write_int64_attribute(hid_t object, const char* name, int64_t value, const std::string& path) {
  Handle space(H5Screate(H5S_SCALAR), H5Sclose);
  Handle attribute(H5Acreate2(object, name, H5T_STD_I64LE, space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  if (!space.valid() || !attribute.valid() || H5Awrite(attribute.get(), H5T_NATIVE_INT64, &value) < 0)
    throw Error(path + ": cannot write attribute '" + name + "' (" + hdf5_reason() + ")");
}

// Rows [begin, end) of `a` (all columns).
std::vector<double> row_slice(const Array2D& a, int64_t begin, int64_t end) {
  return std::vector<double>(a.values.begin() + begin * a.cols, a.values.begin() + end * a.cols);
}

// Columns [first, first + count) of rows [begin, end).
std::vector<double> column_slice(const Array2D& a, int64_t begin, int64_t end, int64_t first, int64_t count) {
  std::vector<double> out;
  out.reserve(static_cast<size_t>((end - begin) * count));
  for (int64_t t = begin; t < end; ++t) out.insert(out.end(), a.row(t) + first, a.row(t) + first + count);
  return out;
}

// A number as Python's json module writes it (Infinity, -Infinity for the unbounded).
std::string python_json_number(double v) {
  if (std::isinf(v)) return v > 0 ? "Infinity" : "-Infinity";
  return nlohmann::json(v).dump();
}

// A Box space as Minari serialises it (serialize_space), as a JSON text.
std::string box_space_text(int64_t width, const std::string& dtype, const std::vector<double>& low,
                           const std::vector<double>& high) {
  auto list = [&](const std::vector<double>& values, double fill) {
    std::string text = "[";
    for (int64_t i = 0; i < width; ++i)
      text += (i ? ", " : "") + python_json_number(values.empty() ? fill : values[static_cast<size_t>(i)]);
    return text + "]";
  };
  const double inf = std::numeric_limits<double>::infinity();
  return "{\"type\": \"Box\", \"dtype\": \"" + dtype + "\", \"shape\": [" + std::to_string(width) + "], \"low\": " +
         list(low, -inf) + ", \"high\": " + list(high, inf) + "}";
}

// A Dict space of Boxes, nested where keys hold "/".
std::string dict_space_text(const std::vector<ObservationPart>& parts, const std::string& dtype) {
  // Build a tree of names, then print it.
  struct Node {
    std::vector<std::pair<std::string, Node>> children;
    int64_t width = -1;
  };
  Node root;
  for (const auto& part : parts) {
    Node* node = &root;
    size_t begin = 0;
    while (true) {
      const size_t slash = part.key.find('/', begin);
      const std::string name = part.key.substr(begin, slash == std::string::npos ? std::string::npos : slash - begin);
      auto it = std::find_if(node->children.begin(), node->children.end(), [&](const auto& c) { return c.first == name; });
      if (it == node->children.end()) {
        node->children.emplace_back(name, Node{});
        it = std::prev(node->children.end());
      }
      node = &it->second;
      if (slash == std::string::npos) break;
      begin = slash + 1;
    }
    node->width = part.columns;
  }
  std::function<std::string(const Node&)> print = [&](const Node& node) -> std::string {
    if (node.children.empty()) return box_space_text(node.width, dtype, {}, {});
    std::string text = "{\"type\": \"Dict\", \"subspaces\": {";
    for (size_t i = 0; i < node.children.size(); ++i)
      text += (i ? ", " : "") + nlohmann::json(node.children[i].first).dump() + ": " + print(node.children[i].second);
    return text + "}}";
  };
  return print(root);
}

// metadata.json's dataset_id by default: the folder's name, versioned.
std::string default_dataset_id(const std::string& dir) {
  namespace fs = std::filesystem;
  std::string name = fs::path(dir).lexically_normal().filename().string();
  if (name.empty() || name == "." || name == "..") name = fs::absolute(dir).lexically_normal().filename().string();
  const size_t v = name.rfind("-v");
  const bool versioned = v != std::string::npos && v + 2 < name.size() &&
                         std::all_of(name.begin() + static_cast<std::ptrdiff_t>(v + 2), name.end(),
                                     [](char c) { return c >= '0' && c <= '9'; });
  return versioned ? name : name + "-v0";
}

// Minari's own dataset ids: (namespace/)name-v<N>, names of letters, digits, _ - and /.
void check_dataset_id(const std::string& id, const std::string& dir) {
  const size_t v = id.rfind("-v");
  bool ok = v != std::string::npos && v > 0 && v + 2 < id.size();
  for (size_t i = 0; ok && i < id.size(); ++i) {
    const char c = id[i];
    ok = (i > v + 1) ? (c >= '0' && c <= '9') : (std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '/');
  }
  if (!ok)
    throw Error(dir + ": dataset id '" + id + "' is not of Minari's form (namespace/)name-v<version>, e.g. fist/pointmaze-left-v0");
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Public API

Dataset read_d4rl(const std::string& path, const ReadOptions& options) {
  QuietHdf5Errors quiet;
  Handle file = open_file(path);
  return read_d4rl_file(file.get(), path, options);
}

Dataset read_minari(const std::string& path, const ReadOptions& options) {
  QuietHdf5Errors quiet;
  Handle file = open_file(path);
  return read_minari_file(file.get(), path, options);
}

DatasetLayout detect_layout(const std::string& path) {
  QuietHdf5Errors quiet;
  Handle file = open_file(path);
  return detect_layout_of(file.get(), path);
}

Dataset read_dataset(const std::string& path, const ReadOptions& options) {
  namespace fs = std::filesystem;
  std::string file_path = path;
  std::error_code ec;
  if (fs::is_directory(path, ec)) {
    // A Minari dataset directory: <id>/data/main_data.hdf5.
    for (const char* inside : {"data/main_data.hdf5", "main_data.hdf5"})
      if (fs::is_regular_file(fs::path(path) / inside, ec)) {
        file_path = (fs::path(path) / inside).string();
        break;
      }
    if (file_path == path) throw Error(path + ": is a directory without data/main_data.hdf5, not a dataset file");
  }
  QuietHdf5Errors quiet;
  Handle file = open_file(file_path);
  switch (detect_layout_of(file.get(), file_path)) {
    case DatasetLayout::D4RL: return read_d4rl_file(file.get(), file_path, options);
    case DatasetLayout::Minari: return read_minari_file(file.get(), file_path, options);
  }
  throw Error(file_path + ": unknown dataset layout");
}

void write_d4rl(const std::string& path, const Dataset& data, const WriteOptions& options) {
  if (options.gzip && (options.gzip_level < 0 || options.gzip_level > 9))
    throw Error(path + ": gzip level must be 0..9, got " + std::to_string(options.gzip_level));
  data.validate(path);
  QuietHdf5Errors quiet;
  if (options.gzip && H5Zfilter_avail(H5Z_FILTER_DEFLATE) <= 0)
    throw Error(path + ": this HDF5 library was built without gzip (deflate) support");

  write_atomically(path, [&](const std::string& temporary) {
    Handle file(H5Fcreate(temporary.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose);
    if (!file.valid()) throw Error(temporary + ": cannot create HDF5 file (" + hdf5_reason() + ")");
    const auto n = static_cast<hsize_t>(data.size());
    const hid_t f = file.get();
    write_reals(f, "observations", {n, static_cast<hsize_t>(data.observation_dim())}, data.observations.values,
                data.precision, Narrowing::Round, options, path, data.observation_dim());
    write_reals(f, "actions", {n, static_cast<hsize_t>(data.action_dim())}, data.actions.values, data.precision,
                Narrowing::Round, options, path, data.action_dim());
    write_reals(f, "rewards", {n}, data.rewards, data.precision, Narrowing::KeepIfLossy, options, path, 1);
    const Handle bool_type = make_bool_type();
    write_array(f, "terminals", {n}, bool_type.get(), bool_type.get(), data.terminals.data(), 1, options, path);
    write_array(f, "timeouts", {n}, bool_type.get(), bool_type.get(), data.timeouts.data(), 1, options, path);
    for (const auto& [name, info] : data.infos)
      write_reals(f, "infos/" + name, {n, static_cast<hsize_t>(info.cols)}, info.values, data.precision,
                  Narrowing::KeepIfLossy, options, path,
                  std::max<int64_t>(info.cols, 1));
    if (data.final_observations.rows > 0)
      write_reals(f, "final_observations",
                  {static_cast<hsize_t>(data.final_observations.rows), static_cast<hsize_t>(data.final_observations.cols)},
                  data.final_observations.values, data.precision, Narrowing::Round, options, path,
                  data.final_observations.cols);
    if (!file.close()) throw Error(temporary + ": cannot finish writing HDF5 file (" + hdf5_reason() + ")");
  });
}

std::vector<std::string> default_observation_keys(const std::vector<std::string>& top_level_keys,
                                                  const std::string& dataset_id) {
  auto has = [&](const char* key) {
    return std::find(top_level_keys.begin(), top_level_keys.end(), key) != top_level_keys.end();
  };
  auto starts = [&](const char* prefix) { return dataset_id.rfind(prefix, 0) == 0; };
  if (starts("D4RL/antmaze/") && has("achieved_goal") && has("observation")) return {"achieved_goal", "observation"};
  if ((starts("D4RL/pointmaze/") || starts("D4RL/kitchen/")) && has("observation")) return {"observation"};
  if (has("observation")) {
    if (has("desired_goal")) return {"observation", "desired_goal"};
    return {"observation"};
  }
  std::vector<std::string> sorted = top_level_keys;
  std::sort(sorted.begin(), sorted.end());
  return sorted;
}

void write_minari(const std::string& dir, const Dataset& data, const WriteOptions& options) {
  namespace fs = std::filesystem;
  if (options.gzip && (options.gzip_level < 0 || options.gzip_level > 9))
    throw Error(dir + ": gzip level must be 0..9, got " + std::to_string(options.gzip_level));
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
    throw Error(dir + ": is a file; the Minari layout is a folder (dir/data/main_data.hdf5 and metadata.json)");
  data.validate(dir);
  const bool have_final = data.final_observations.rows > 0;
  if (!have_final && !options.drop_last_step)
    throw Error(dir + ": the data hold no final observations (the observation after each episode's last action; "
                "D4RL files do not record it) and a Minari episode needs one; drop each episode's last step instead "
                "(drop_last_step: its observation becomes the final one)");
  const auto A = data.action_dim();
  for (const auto* bounds : {&options.action_low, &options.action_high})
    if (!bounds->empty() && static_cast<int64_t>(bounds->size()) != A)
      throw Error(dir + ": the action bounds have " + std::to_string(bounds->size()) + " values; expected " +
                  std::to_string(A) + ", one per action column");
  const std::string id = options.dataset_id.empty() ? default_dataset_id(dir) : options.dataset_id;
  check_dataset_id(id, dir);
  QuietHdf5Errors quiet;
  if (options.gzip && H5Zfilter_avail(H5Z_FILTER_DEFLATE) <= 0)
    throw Error(dir + ": this HDF5 library was built without gzip (deflate) support");

  const std::string data_dir = (fs::path(dir) / "data").string();
  const std::string file_path = (fs::path(data_dir) / "main_data.hdf5").string();
  const std::vector<Episode> episodes = split_episodes(data);
  const Handle bool_type = make_bool_type();
  int64_t written_episodes = 0, written_steps = 0;
  write_atomically(file_path, [&](const std::string& temporary) {
    Handle file(H5Fcreate(temporary.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose);
    if (!file.valid()) throw Error(temporary + ": cannot create HDF5 file (" + hdf5_reason() + ")");
    for (size_t k = 0; k < episodes.size(); ++k) {
      const Episode& e = episodes[k];
      const int64_t steps = have_final ? e.length() : e.length() - 1;
      if (steps <= 0) continue;
      const std::string name = "episode_" + std::to_string(written_episodes);
      Handle group(H5Gcreate2(file.get(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
      if (!group.valid()) fail_key(file_path, name, "cannot be created (" + hdf5_reason() + ")");
      write_int64_attribute(group.get(), "id", written_episodes, file_path);
      write_int64_attribute(group.get(), "total_steps", steps, file_path);
      // Observations 0..T: the episode's rows, then its final observation.
      Array2D observations(steps + 1, data.observation_dim());
      std::copy_n(data.observations.row(e.begin), steps * data.observation_dim(), observations.values.begin());
      const double* last = have_final ? data.final_observations.row(static_cast<int64_t>(k)) : data.observations.row(e.end - 1);
      std::copy_n(last, data.observation_dim(), observations.row(steps));
      const auto rows = static_cast<hsize_t>(steps);
      if (data.observation_keys.empty()) {
        write_reals(file.get(), name + "/observations", {rows + 1, static_cast<hsize_t>(data.observation_dim())},
                    observations.values, data.precision, Narrowing::Round, options, file_path, data.observation_dim(), true);
      } else {
        int64_t first = 0;
        for (const auto& part : data.observation_keys) {
          write_reals(file.get(), name + "/observations/" + part.key, {rows + 1, static_cast<hsize_t>(part.columns)},
                      column_slice(observations, 0, steps + 1, first, part.columns), data.precision, Narrowing::Round,
                      options, file_path, part.columns, true);
          first += part.columns;
        }
      }
      write_reals(file.get(), name + "/actions", {rows, static_cast<hsize_t>(A)}, row_slice(data.actions, e.begin, e.begin + steps),
                  data.precision, Narrowing::Round, options, file_path, A, true);
      const std::vector<double> rewards(data.rewards.begin() + e.begin, data.rewards.begin() + e.begin + steps);
      write_reals(file.get(), name + "/rewards", {rows}, rewards, Precision::Float64, Narrowing::Round, options, file_path, 1, true);
      std::vector<uint8_t> terminations(data.terminals.begin() + e.begin, data.terminals.begin() + e.begin + steps);
      std::vector<uint8_t> truncations(data.timeouts.begin() + e.begin, data.timeouts.begin() + e.begin + steps);
      if (!have_final) {
        // The dropped step's flags end the shortened episode.
        truncations.back() = data.terminals[static_cast<size_t>(e.end - 1)] ? 0 : 1;
        terminations.back() = data.terminals[static_cast<size_t>(e.end - 1)];
      }
      write_array(file.get(), name + "/terminations", {rows}, bool_type.get(), bool_type.get(), terminations.data(), 1,
                  options, file_path, true);
      write_array(file.get(), name + "/truncations", {rows}, bool_type.get(), bool_type.get(), truncations.data(), 1,
                  options, file_path, true);
      for (const auto& [info_name, info] : data.infos) {
        std::vector<hsize_t> dims{rows};
        if (info.cols != 1) dims.push_back(static_cast<hsize_t>(info.cols));
        write_reals(file.get(), name + "/infos/" + info_name, dims, row_slice(info, e.begin, e.begin + steps), data.precision,
                    Narrowing::KeepIfLossy, options, file_path, std::max<int64_t>(info.cols, 1), true);
      }
      ++written_episodes;
      written_steps += steps;
    }
    if (written_episodes == 0) throw Error(dir + ": no episode has a step to write");
    if (!file.close()) throw Error(temporary + ": cannot finish writing HDF5 file (" + hdf5_reason() + ")");
  });

  const std::string dtype = data.precision == Precision::Float32 ? "float32" : "float64";
  nlohmann::ordered_json metadata;
  metadata["total_episodes"] = written_episodes;
  metadata["total_steps"] = written_steps;
  metadata["data_format"] = "hdf5";
  metadata["observation_space"] = data.observation_keys.empty()
                                      ? box_space_text(data.observation_dim(), dtype, {}, {})
                                      : dict_space_text(data.observation_keys, dtype);
  metadata["action_space"] = box_space_text(A, dtype, options.action_low, options.action_high);
  metadata["dataset_id"] = id;
  metadata["minari_version"] = "0.5.0";  // the storage layout fist writes is Minari 0.5's
  metadata["algorithm_name"] = "fist";
  nlohmann::ordered_json keys = nlohmann::ordered_json::array();
  for (const auto& part : data.observation_keys) keys.push_back(part.key);
  if (!data.observation_keys.empty()) metadata["fist_observation_keys"] = keys;
  metadata["dataset_size"] = std::round(static_cast<double>(fs::file_size(file_path, ec)) / 1e5) / 10.0;
  write_text_atomically((fs::path(data_dir) / "metadata.json").string(), metadata.dump(2) + "\n");
}

std::string dataset_path(const std::string& dir, const std::string& name, DatasetLayout layout) {
  return (std::filesystem::path(dir) / (layout == DatasetLayout::Minari ? name : name + ".h5")).string();
}

void write_dataset(const std::string& path, const Dataset& data, const WriteOptions& options) {
  if (options.layout == DatasetLayout::Minari) return write_minari(path, data, options);
  write_d4rl(path, data, options);
}

}  // namespace fist

#include "fist/data/hdf5_io.h"

#include <hdf5.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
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

// One episode as flat rows (final observation dropped, last row ending the episode).
Dataset read_minari_episode(hid_t episode, const std::string& episode_key, const std::string& path,
                            const ReadOptions& options, Precision* observation_precision) {
  auto key_of = [&](const std::string& name) { return episode_key + "/" + name; };
  Dataset ep;

  require_dataset(episode, "actions", path, key_of("actions"),
                  "dict or tuple action spaces are not supported; flatten them into one array");
  ep.actions = to_matrix(read_numeric(episode, "actions", path, key_of("actions")), true, path, key_of("actions"),
                         "1-D (T,) or 2-D (T, A)");
  const int64_t steps = ep.actions.rows;

  require_dataset(episode, "observations", path, key_of("observations"),
                  "dict or tuple observation spaces are not supported; flatten them into one array");
  NumericArray observations = read_numeric(episode, "observations", path, key_of("observations"));
  *observation_precision = precision_of(observations);
  ep.observations = to_matrix(std::move(observations), true, path, key_of("observations"), "1-D (T+1,) or 2-D (T+1, S)");
  if (ep.observations.rows != steps + 1)
    fail_key(path, key_of("observations"),
             "has " + std::to_string(ep.observations.rows) + " rows; expected " + std::to_string(steps + 1) +
                 " (one more than the " + std::to_string(steps) + " actions: Minari stores the final observation)");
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

  ep.validate(path + ": " + episode_key);
  if (steps > 0 && !ep.terminals.back()) ep.timeouts.back() = 1;
  return ep;
}

void append_rows(Array2D& dst, const Array2D& src) {
  dst.values.insert(dst.values.end(), src.values.begin(), src.values.end());
  dst.rows += src.rows;
}

Dataset read_minari_file(hid_t file, const std::string& path, const ReadOptions& options) {
  const std::vector<EpisodeGroup> groups = episode_groups(file, path);
  if (groups.empty()) throw Error(path + ": no 'episode_<id>' groups found (not a Minari file?)");

  Dataset data;
  bool first = true;
  for (const EpisodeGroup& group : groups) {
    Handle handle = open_group(file, group.name, path, group.name);
    Precision precision = Precision::Float32;
    Dataset ep = read_minari_episode(handle.get(), group.name, path, options, &precision);
    if (first) {
      // The first episode fixes the widths every later episode must match.
      data.precision = precision;
      data.observations = Array2D(0, ep.observation_dim());
      data.actions = Array2D(0, ep.action_dim());
      for (const auto& [name, info] : ep.infos) data.infos[name] = Array2D(0, info.cols);
      first = false;
    }
    auto check_width = [&](const std::string& key, int64_t expected, int64_t got) {
      if (expected != got)
        fail_key(path, group.name + "/" + key,
                 "has " + std::to_string(got) + " columns but earlier episodes have " + std::to_string(expected));
    };
    check_width("observations", data.observation_dim(), ep.observation_dim());
    check_width("actions", data.action_dim(), ep.action_dim());
    for (const auto& [name, info] : data.infos) {
      auto it = ep.infos.find(name);
      if (it == ep.infos.end()) throw Error(path + ": missing key '" + group.name + "/infos/" + name + "' (earlier episodes have it)");
      check_width("infos/" + name, info.cols, it->second.cols);
    }
    for (const auto& [name, info] : ep.infos)
      if (!data.infos.count(name))
        fail_key(path, group.name + "/infos/" + name, "is not present in earlier episodes");

    append_rows(data.observations, ep.observations);
    append_rows(data.actions, ep.actions);
    for (auto& [name, info] : data.infos) append_rows(info, ep.infos.at(name));
    data.rewards.insert(data.rewards.end(), ep.rewards.begin(), ep.rewards.end());
    data.terminals.insert(data.terminals.end(), ep.terminals.begin(), ep.terminals.end());
    data.timeouts.insert(data.timeouts.end(), ep.timeouts.begin(), ep.timeouts.end());
  }
  if (data.size() == 0) throw Error(path + ": the Minari episodes hold no steps");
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

void write_array(hid_t file, const std::string& key, const std::vector<hsize_t>& dims, hid_t file_type,
                 hid_t memory_type, const void* values, size_t element_size, const WriteOptions& options,
                 const std::string& path) {
  auto check = [&](bool ok, const std::string& what) {
    if (!ok) fail_key(path, key, "cannot be written: " + what + " (" + hdf5_reason() + ")");
  };
  Handle space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose);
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
  // HDF5 refuses zero-sized chunks, so empty arrays are stored contiguous.
  if (options.gzip && count > 0) {
    std::vector<hsize_t> chunk = dims;
    const size_t row_bytes = row_elements * element_size;
    chunk[0] = static_cast<hsize_t>(std::clamp<size_t>(kChunkBytes / row_bytes, 1, static_cast<size_t>(dims[0])));
    check(H5Pset_chunk(create_props.get(), static_cast<int>(chunk.size()), chunk.data()) >= 0, "chunking");
    // Shuffling bytes first lets deflate find the repetition in float exponents.
    check(H5Pset_shuffle(create_props.get()) >= 0, "shuffle filter");
    check(H5Pset_deflate(create_props.get(), static_cast<unsigned>(options.gzip_level)) >= 0, "gzip filter");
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
                 int64_t cols) {
  auto write_float64 = [&] {
    write_array(file, key, dims, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, values.data(), sizeof(double), options, path);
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
  write_array(file, key, dims, H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, narrowed.data(), sizeof(float), options, path);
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
    if (!file.close()) throw Error(temporary + ": cannot finish writing HDF5 file (" + hdf5_reason() + ")");
  });
}

}  // namespace fist

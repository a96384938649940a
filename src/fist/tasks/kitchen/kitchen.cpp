#include "fist/tasks/kitchen/kitchen.h"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "fist/common/error.h"

namespace fist {

namespace {

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error("cannot read the Kitchen robot config '" + path + "'");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// The value of attribute `key` in the element `<tag .../>` of `xml` (the config is flat: one
// element per qpos, attributes in quotes), or fist::Error naming the file, element and attribute.
std::string config_attribute(const std::string& xml, const std::string& path, const std::string& tag,
                             const std::string& key) {
  size_t at = 0;
  for (;;) {
    at = xml.find("<" + tag, at);
    if (at == std::string::npos) throw Error("Kitchen robot config '" + path + "' has no <" + tag + "> element");
    const size_t after = at + 1 + tag.size();
    if (after < xml.size() && std::isspace(static_cast<unsigned char>(xml[after]))) break;
    at = after;  // e.g. <qpos10 when looking for <qpos1
  }
  const size_t end = xml.find('>', at);
  const std::string element = xml.substr(at, end == std::string::npos ? std::string::npos : end - at);
  for (size_t k = element.find(key); k != std::string::npos; k = element.find(key, k + 1)) {
    if (!std::isspace(static_cast<unsigned char>(element[k - 1]))) continue;
    size_t v = k + key.size();
    while (v < element.size() && std::isspace(static_cast<unsigned char>(element[v]))) ++v;
    if (v >= element.size() || element[v] != '=') continue;
    ++v;
    while (v < element.size() && std::isspace(static_cast<unsigned char>(element[v]))) ++v;
    if (v >= element.size() || (element[v] != '\'' && element[v] != '"')) break;
    const size_t close = element.find(element[v], v + 1);
    if (close == std::string::npos) break;
    return element.substr(v + 1, close - v - 1);
  }
  throw Error("Kitchen robot config '" + path + "': <" + tag + "> has no " + key + " attribute");
}

std::vector<double> config_numbers(const std::string& xml, const std::string& path, const std::string& tag,
                                   const std::string& key, size_t count) {
  const std::string text = config_attribute(xml, path, tag, key);
  std::istringstream in(text);
  std::vector<double> v;
  double x;
  while (in >> x) v.push_back(x);
  if (v.size() != count || !in.eof())
    throw Error("Kitchen robot config '" + path + "': <" + tag + "> " + key + "='" + text + "' should be " +
                std::to_string(count) + " number(s)");
  return v;
}

}  // namespace

std::string KitchenModel::default_folder() {
  const char* dir = std::getenv(kFolderVariable);
  if (!dir || !*dir)
    throw Error(std::string("no Kitchen model folder given and ") + kFolderVariable +
                " is not set (it names a folder in D4RL's d4rl/kitchen/ layout, holding " + kModelFile + ")");
  return dir;
}

KitchenModel::KitchenModel(const std::string& folder) : folder_(folder.empty() ? default_folder() : folder) {
  namespace fs = std::filesystem;
  const std::string model_path = (fs::path(folder_) / kModelFile).string();
  const std::string config_path = (fs::path(folder_) / kConfigFile).string();
  // Both files are checked before the (slow) compile, so a wrong folder fails at once.
  for (const std::string& p : {model_path, config_path})
    if (!fs::is_regular_file(p))
      throw Error("Kitchen model folder '" + folder_ + "' lacks '" + p + "' (expected D4RL's d4rl/kitchen/ layout" +
                  (folder.empty() ? std::string("; the folder comes from ") + kFolderVariable : std::string()) + ")");

  // Robot limits and noise, read as D4RL reads them: element qpos<i> for each of the 30 qpos values.
  const std::string config = read_file(config_path);
  for (int i = 0; i < kQpos; ++i) {
    const std::string tag = "qpos" + std::to_string(i);
    noise_amplitude_[static_cast<size_t>(i)] = config_numbers(config, config_path, tag, "pos_noise_amp", 1)[0];
    if (i >= kRobotDofs) continue;
    const auto p = config_numbers(config, config_path, tag, "pos_bound", 2);
    const auto v = config_numbers(config, config_path, tag, "vel_bound", 2);
    position_low_[static_cast<size_t>(i)] = p[0];
    position_high_[static_cast<size_t>(i)] = p[1];
    velocity_low_[static_cast<size_t>(i)] = v[0];
    velocity_high_[static_cast<size_t>(i)] = v[1];
  }

  char error[1000] = "";
  model_ = mj_loadXML(model_path.c_str(), nullptr, error, sizeof error);
  if (!model_) throw Error("MuJoCo could not load the Kitchen model '" + model_path + "': " + error);

  // What the environment relies on; a different model fails here rather than stepping wrongly.
  const auto fail = [&](const std::string& what) {
    mj_deleteModel(model_);
    model_ = nullptr;
    throw Error("Kitchen model '" + model_path + "': " + what);
  };
  if (model_->nq != kQpos || model_->nv != kQvel || model_->nu != kRobotDofs)
    fail("expected nq 30, nv 29, nu 9; got nq " + std::to_string(model_->nq) + ", nv " +
         std::to_string(model_->nv) + ", nu " + std::to_string(model_->nu));
  if (std::abs(model_->opt.timestep - 0.002) > 1e-12)
    fail("expected timestep 0.002, got " + std::to_string(model_->opt.timestep));
  for (int i = 0; i < kRobotDofs; ++i) {
    const int joint = model_->actuator_trnid[2 * i];
    const bool servo = model_->actuator_trntype[i] == mjTRN_JOINT && model_->jnt_qposadr[joint] == i &&
                       model_->actuator_dyntype[i] == mjDYN_NONE && model_->actuator_gaintype[i] == mjGAIN_FIXED &&
                       model_->actuator_biastype[i] == mjBIAS_AFFINE &&
                       model_->actuator_biasprm[i * mjNBIAS + 1] == -model_->actuator_gainprm[i * mjNGAIN];
    if (!servo) fail("actuator " + std::to_string(i) + " is not a position servo on qpos " + std::to_string(i));
  }
  for (const auto& s : kitchen_subtasks()) {
    const int id = mj_name2id(model_, mjOBJ_SITE, s.handle_site);
    if (id < 0) fail(std::string("no site '") + s.handle_site + "' (the " + s.name + " handle)");
    handle_sites_[static_cast<size_t>(s.id)] = id;
  }
  end_effector_site_ = mj_name2id(model_, mjOBJ_SITE, "end_effector");
  if (end_effector_site_ < 0) fail("no site 'end_effector'");
}

KitchenModel::~KitchenModel() {
  if (model_) mj_deleteModel(model_);
}

const std::array<double, Kitchen::kQpos> Kitchen::kInitQpos = {
    0.148388023,     -1.76848573,     1.84390296,      -2.47685760,     0.260252026,     0.712533105,
    1.59515394,      0.0479267505,    0.0371350919,    -2.66279850e-4,  -5.18043486e-5,  3.12877220e-5,
    -4.51199853e-5,  -3.90842156e-6,  -4.22629655e-5,  6.28065475e-5,   4.04984708e-5,   4.62730939e-4,
    -2.26906415e-4,  -4.65501369e-4,  -6.44129196e-3,  -1.77048263e-3,  1.08009684e-3,   -0.269397440,
    0.350383255,     1.61944683,      1.00618764,      4.06395120e-3,   -6.62095997e-3,  -2.68278933e-4};

Kitchen::Kitchen(std::shared_ptr<const KitchenModel> model, std::vector<KitchenSubtask> goal)
    : model_(std::move(model)) {
  if (!model_) throw Error("Kitchen: no model");
  data_ = mj_makeData(model_->model());
  if (!data_) throw Error("MuJoCo: cannot allocate simulation data for the Kitchen");
  for (int i = 0; i < kQpos; ++i)
    noise_[static_cast<size_t>(i)] = kNoiseRatio * model_->noise_amplitude()[static_cast<size_t>(i)];
  set_goal(std::move(goal));
  reset(0);
}

Kitchen::~Kitchen() {
  if (data_) mj_deleteData(data_);
}

void Kitchen::set_goal(std::vector<KitchenSubtask> goal) {
  goal_ = std::move(goal);
  goal_block_ = kitchen_goal_block(goal_);
}

void Kitchen::reset(uint64_t seed) {
  rng_.seed_with(seed);
  reset();
}

void Kitchen::reset() {
  double start[kQpos + kQvel] = {};
  std::copy(kInitQpos.begin(), kInitQpos.end(), start);
  reset_to(start);
}

std::vector<double> kitchen_reset_start() {
  std::vector<double> start(Kitchen::kInitQpos.begin(), Kitchen::kInitQpos.end());
  start.resize(Kitchen::kQpos + Kitchen::kQvel, 0.0);
  return start;
}

std::vector<double> kitchen_perturbed_start(const KitchenModel& model, double noise, Rng& rng) {
  if (!(noise >= 0) || !std::isfinite(noise))
    throw Error("Kitchen start noise must be a number of rad >= 0, got " + std::to_string(noise));
  std::vector<double> start = kitchen_reset_start();
  constexpr size_t kArmJoints = 7;  // the robot's first qpos values; the fingers follow
  for (size_t j = 0; j < kArmJoints; ++j)
    start[j] = std::clamp(start[j] + rng.uniform(-noise, noise), model.position_low()[j], model.position_high()[j]);
  return start;
}

void Kitchen::reset_to(const double* start) {
  const mjModel* m = model_->model();
  mj_resetData(m, data_);
  std::copy(start, start + kQpos, data_->qpos);
  std::copy(start + kQpos, start + kQpos + kQvel, data_->qvel);
  mj_forward(m, data_);
  observe();
}

void Kitchen::observe() {
  for (int i = 0; i < kQpos; ++i)
    observed_[static_cast<size_t>(i)] = data_->qpos[i] + noise_[static_cast<size_t>(i)] * rng_.uniform(-1.0, 1.0);
}

void Kitchen::step(const double* action) {
  const mjModel* m = model_->model();
  const KitchenModel& km = *model_;
  // The target builds on the last observation, noise included, as D4RL's velocity-action robot does.
  const double duration = kSubsteps * m->opt.timestep;
  for (int i = 0; i < kRobotDofs; ++i) {
    const size_t k = static_cast<size_t>(i);
    const double a = std::isfinite(action[i]) ? std::clamp(action[i], -1.0, 1.0) : 0.0;
    const double velocity = std::clamp(kActionScale * a, km.velocity_low()[k], km.velocity_high()[k]);
    data_->ctrl[i] = std::clamp(observed_[k] + velocity * duration, km.position_low()[k], km.position_high()[k]);
  }
  for (int s = 0; s < kSubsteps; ++s) mj_step(m, data_);
  observe();
}

void Kitchen::observation(double* out) const {
  std::copy(observed_.begin(), observed_.end(), out);
  std::copy(goal_block_.begin(), goal_block_.end(), out + kQpos);
}

size_t Kitchen::state_size() const {
  return static_cast<size_t>(kQpos + kQvel + model_->model()->na + kRobotDofs + kQvel + kQpos + 10);
}

double Kitchen::step_seconds() const { return kSubsteps * model_->model()->opt.timestep; }

RenderCamera Kitchen::camera() {
  RenderCamera c;
  c.lookat[0] = -0.3;
  c.lookat[1] = 0.5;
  c.lookat[2] = 2.1;
  c.distance = 2.2;
  c.azimuth = 70;
  c.elevation = -25;
  return c;
}

bool Kitchen::render(int width, int height, uint8_t* rgb) {
  render_frame(renderer_, model_->model(), data_, camera(), width, height, rgb);
  return true;
}

std::vector<double> Kitchen::state() const {
  const int na = model_->model()->na;
  std::vector<double> s;
  s.reserve(state_size());
  s.insert(s.end(), data_->qpos, data_->qpos + kQpos);
  s.insert(s.end(), data_->qvel, data_->qvel + kQvel);
  s.insert(s.end(), data_->act, data_->act + na);
  s.insert(s.end(), data_->ctrl, data_->ctrl + kRobotDofs);
  s.insert(s.end(), data_->qacc_warmstart, data_->qacc_warmstart + kQvel);
  s.insert(s.end(), observed_.begin(), observed_.end());
  const Rng::State r = rng_.state();
  for (uint64_t w : r.s) {
    s.push_back(static_cast<double>(w >> 32));  // 32-bit halves are exact in a double
    s.push_back(static_cast<double>(w & 0xffffffffu));
  }
  s.push_back(r.has_spare ? 1.0 : 0.0);
  s.push_back(r.spare);
  return s;
}

void Kitchen::set_state(const std::vector<double>& s) {
  if (s.size() != state_size())
    throw Error("Kitchen state needs " + std::to_string(state_size()) + " values, got " + std::to_string(s.size()));
  const mjModel* m = model_->model();
  const int na = m->na;
  const double* p = s.data();
  mj_resetData(m, data_);
  std::copy(p, p + kQpos, data_->qpos);
  p += kQpos;
  std::copy(p, p + kQvel, data_->qvel);
  p += kQvel;
  std::copy(p, p + na, data_->act);
  p += na;
  std::copy(p, p + kRobotDofs, data_->ctrl);
  p += kRobotDofs;
  mj_forward(m, data_);
  // After mj_forward, which overwrites the warm start with its own solution.
  std::copy(p, p + kQvel, data_->qacc_warmstart);
  p += kQvel;
  std::copy(p, p + kQpos, observed_.begin());
  p += kQpos;
  Rng::State r{};
  for (auto& w : r.s) {
    w = (static_cast<uint64_t>(p[0]) << 32) | static_cast<uint64_t>(p[1]);
    p += 2;
  }
  r.has_spare = p[0] != 0.0;
  r.spare = p[1];
  rng_.set_state(r);
}

const double* Kitchen::qpos() const { return data_->qpos; }
const double* Kitchen::qvel() const { return data_->qvel; }
const double* Kitchen::position_target() const { return data_->ctrl; }

std::array<double, 3> Kitchen::site_position(int site) const {
  if (site < 0 || site >= model_->model()->nsite) throw Error("Kitchen: no site " + std::to_string(site));
  // After mj_step the site positions are those before the last integration; recompute them for now.
  mj_kinematics(model_->model(), data_);
  const double* x = data_->site_xpos + 3 * site;
  return {x[0], x[1], x[2]};
}

}  // namespace fist

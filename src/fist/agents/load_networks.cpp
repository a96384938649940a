#include "fist/agents/load_networks.h"

#include "fist/agents/export_networks.h"
#include "fist/common/error.h"
#include "fist/training/distance_trainer.h"
#include "fist/training/skill_trainer.h"

namespace fist {

FistNetworks load_fist_networks(const std::string& skills_path, const std::string& distance_path) {
  SkillModelInfo info;
  auto model = load_skill_model(skills_path, &info);
  DistanceModel distance{nullptr};
  if (!distance_path.empty()) {
    distance = load_distance_model(distance_path);
    check_distance_fits_skills(distance->config().state_dim, distance_path, model->config().state_dim, skills_path);
  }
  FistNetworks networks = export_fist_networks(*model, distance ? distance.get() : nullptr);
  networks.horizon = info.horizon;
  return networks;
}

void check_distance_fits_skills(int64_t distance_state_dim, const std::string& distance_path, int64_t skills_state_dim,
                                const std::string& skills_path) {
  if (distance_state_dim != skills_state_dim)
    throw Error(distance_path + ": the distance model reads states of " + std::to_string(distance_state_dim) +
                " values, the skill model " + skills_path + " states of " + std::to_string(skills_state_dim) +
                " (models of two tasks?)");
}

}  // namespace fist

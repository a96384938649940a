#include "fist/agents/load_networks.h"

#include "fist/agents/export_networks.h"
#include "fist/training/distance_trainer.h"
#include "fist/training/skill_trainer.h"

namespace fist {

FistNetworks load_fist_networks(const std::string& skills_path, const std::string& distance_path) {
  auto model = load_skill_model(skills_path);
  DistanceModel distance{nullptr};
  if (!distance_path.empty()) distance = load_distance_model(distance_path);
  return export_fist_networks(*model, distance ? distance.get() : nullptr);
}

}  // namespace fist

#include "fist/evaluation/metric.h"

#include "fist/common/error.h"

namespace fist {

size_t metric_index(const std::vector<MetricSpec>& specs, const std::string& name) {
  std::string known;
  for (size_t i = 0; i < specs.size(); ++i) {
    if (specs[i].name == name) return i;
    known += (known.empty() ? "" : ", ") + specs[i].name;
  }
  throw Error("unknown metric '" + name + "' (expected one of: " + known + ")");
}

}  // namespace fist

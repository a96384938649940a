// The methods every task offers, as --help and the results pages present them.
#include "fist/tasks/registry.h"

#include <gtest/gtest.h>

#include <set>

namespace fist {

// Every method names its origin, and a beyond-the-paper method says so in its own description, so
// that nothing of this project's research passes for the paper's; the paper's methods are the paper's.
TEST(Methods, EveryBeyondThePaperMethodSaysSoAndThePapersAreMarkedTheirs) {
  std::set<std::string> beyond;
  for (const Task* task : tasks())
    for (const Method& m : task_method_list(*task)) {
      EXPECT_EQ(origin_named(origin_name(m.origin), m.name), m.origin) << m.name;
      if (m.origin == MethodOrigin::BeyondThePaper) {
        EXPECT_NE(m.description.find("beyond the paper"), std::string::npos) << task->name() << ": " << m.name;
        beyond.insert(m.name);
      }
    }
  EXPECT_EQ(beyond, (std::set<std::string>{"fist-anywhere", "fist-mean-z", "fist-oracle", "fist-position",
                                           "fist-position-relative", "fist-position-anywhere", "fist-egocentric",
                                           "fist-egocentric-anywhere"}));
  for (const char* paper : {"fist", "spirl", "bc", "goal-bc", "fist-euclidean", "spirl-closest", "spirl-h-steps",
                            "fist-no-ft", "fist-no-pretrain", "fist-one-shot", "spirl-one-shot"})
    EXPECT_EQ(find_method(task_method_list(find_task("pointmaze")), paper).origin, MethodOrigin::Paper) << paper;
  EXPECT_EQ(find_method(task_method_list(find_task("pointmaze")), "spirl-prior-ft").origin, MethodOrigin::Authors);
  EXPECT_EQ(find_method(task_method_list(find_task("pointmaze")), "fist-oracle").origin, MethodOrigin::Paper);
  EXPECT_EQ(find_method(task_method_list(find_task("antmaze")), "fist-oracle").origin, MethodOrigin::BeyondThePaper);
}

}  // namespace fist

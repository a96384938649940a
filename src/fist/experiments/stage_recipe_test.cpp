#include "fist/experiments/stage_recipe.h"

#include <gtest/gtest.h>

#include "fist/common/error.h"

namespace fist {
namespace {

std::string key(StageInput input, const std::string& start, const std::string& data, const std::string& demos) {
  return stage_parent_key({"stage", "{}", input, start}, data, demos);
}

TEST(StageRecipe, EveryStageThatReadsTheDemosIsKeyedByThem) {
  for (const StageInput input : {StageInput::Demos, StageInput::FirstDemo, StageInput::DataAndDemos})
    for (const std::string start : {"", "skills-1/model.pt"})
      EXPECT_NE(key(input, start, "data", "generated demos"), key(input, start, "data", "user demos"))
          << stage_input_name(input) << ", start '" << start << "'";
}

TEST(StageRecipe, AStageOnTheDataFromScratchIsKeyedByTheData) {
  EXPECT_NE(key(StageInput::Data, "", "data v1", "demos"), key(StageInput::Data, "", "data v2", "demos"));
  EXPECT_NE(key(StageInput::DataAndDemos, "", "data v1", "demos"), key(StageInput::DataAndDemos, "", "data v2", "demos"));
}

TEST(StageRecipe, AStageIsKeyedByTheModelItStartsFrom) {
  EXPECT_NE(key(StageInput::Demos, "skills-1/model.pt", "data", "demos"),
            key(StageInput::Demos, "skills-2/model.pt", "data", "demos"));
  EXPECT_NE(key(StageInput::Demos, "skills-1/model.pt", "data", "demos"), key(StageInput::Demos, "", "data", "demos"));
}

TEST(StageRecipe, AStageThatReadsNothingIsKeyedByItsSettingsAlone) {
  EXPECT_EQ(key(StageInput::None, "", "data v1", "demos v1"), key(StageInput::None, "", "data v2", "demos v2"));
}

TEST(StageRecipe, KeysOfTheStagesBeforeRecipesAreKept) {
  // Existing work directories keep their cache: the parents as the stages named them by hand.
  EXPECT_EQ(key(StageInput::Data, "", "D", "M"), "D");
  EXPECT_EQ(key(StageInput::Demos, "", "D", "M"), "M");
  EXPECT_EQ(key(StageInput::Demos, "s/model.pt", "D", "M"), "s/model.pt|M");
  EXPECT_EQ(key(StageInput::FirstDemo, "s/model.pt", "D", "M"), "s/model.pt|M");
  EXPECT_EQ(key(StageInput::DataAndDemos, "d/model.pt", "D", "M"), "d/model.pt|M");
  EXPECT_EQ(key(StageInput::None, "", "D", "M"), "");
  StageRecipe own{"skills_noisy", "{}", StageInput::OwnData};
  own.own_data_key = "N";
  EXPECT_EQ(stage_parent_key(own, "D", "M"), "N");
}

TEST(StageRecipe, AMissingInputKeyIsAnErrorNamingTheStage) {
  const StageRecipe own{"skills_noisy", "{}", StageInput::OwnData};
  try {
    stage_parent_key(own, "D", "M");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("skills_noisy"), std::string::npos) << e.what();
  }
  EXPECT_THROW(key(StageInput::Demos, "", "D", ""), Error);
}

}  // namespace
}  // namespace fist

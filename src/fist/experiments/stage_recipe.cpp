#include "fist/experiments/stage_recipe.h"

#include "fist/common/error.h"

namespace fist {

const char* stage_input_name(StageInput input) {
  switch (input) {
    case StageInput::None: return "nothing";
    case StageInput::Data: return "the offline data";
    case StageInput::Demos: return "the demos";
    case StageInput::FirstDemo: return "the first demo";
    case StageInput::DataAndDemos: return "the offline data and the demos";
    case StageInput::OwnData: return "the method's own data";
  }
  return "?";
}

std::string stage_parent_key(const StageRecipe& recipe, const std::string& data_key, const std::string& demos_key) {
  const auto need = [&](const std::string& key, const char* what) -> const std::string& {
    if (key.empty())
      throw Error("stage '" + recipe.kind + "' trains on " + stage_input_name(recipe.input) + " but " + what +
                  " has no key");
    return key;
  };
  std::string input;
  switch (recipe.input) {
    case StageInput::None: break;
    case StageInput::Data:
      if (recipe.start_model.empty()) input = need(data_key, "the offline data");
      break;
    case StageInput::Demos:
    case StageInput::FirstDemo:  // a part of the demos: their key, the stage's kind tells which part
      input = need(demos_key, "the demos");
      break;
    case StageInput::DataAndDemos:
      input = recipe.start_model.empty() ? need(data_key, "the offline data") + "|" + need(demos_key, "the demos")
                                         : need(demos_key, "the demos");
      break;
    case StageInput::OwnData: input = need(recipe.own_data_key, "its data"); break;
  }
  if (recipe.start_model.empty()) return input;
  return input.empty() ? recipe.start_model : recipe.start_model + "|" + input;
}

}  // namespace fist

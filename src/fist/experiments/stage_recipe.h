#pragma once
// A method's own stage as a value: what it trains on, its settings and the model it starts from.
// Every stage directory of a reproduction is named by stage_key() of its recipe, so a stage that
// trains on the demos cannot leave them out of its key (docs/design.md, the stage cache).
#include <string>

namespace fist {

// What a stage trains on.
enum class StageInput {
  None,          // nothing read: a stage that makes a file from its settings alone (generated data)
  Data,          // the variant's offline data
  Demos,         // the demos
  FirstDemo,     // the first demo alone (a part of the demos)
  DataAndDemos,  // the offline data with pairs from the demos (a distance's fine-tuning)
  OwnData,       // data a stage of the method made: StageRecipe::own_data_key identifies it
};

struct StageRecipe {
  std::string kind;             // the directory's name before the key: "skills_finetuned"
  std::string settings;         // JSON text of every setting that changes the result
  StageInput input = StageInput::None;
  std::string start_model = {};   // the model it starts from; empty from scratch
  std::string own_data_key = {};  // StageInput::OwnData: the settings of the data it trains on
};

// The stage's parent key, from which (with its settings) its directory is named: the model it
// starts from, then what identifies what it trains on (`data_key`: the variant's data; `demos_key`:
// the demos). Beside a start model the offline data's key is left out: a start model of a variant
// was trained on that variant's data (its own key holds the data's), so it is already in the key,
// and the keys of the stages that existed before recipes stay as they were. Throws fist::Error
// naming the stage when an input's key is missing (an OwnData recipe without its data's key).
std::string stage_parent_key(const StageRecipe& recipe, const std::string& data_key, const std::string& demos_key);

// "data", "demos", "the first demo", ...: as the results' stage list names them.
const char* stage_input_name(StageInput input);

}  // namespace fist

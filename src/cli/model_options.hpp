// --model as predict and overlay read it: nothing (the shipped pretrained model), one model file from `ratbody train`,
// or A,B,... (an ensemble: their mean is the prediction, their spread is written as spread_mm). Checked before any
// work; loading checks that an ensemble's members share keypoints and points.
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "cli/args.hpp"
#include "ratbody/backend.hpp"
#include "ratbody/model/ratbodyformer.hpp"

namespace ratbody::cli {

void add_model_option(Args& a);

struct ModelChoice {
  bool shipped = true;
  std::vector<std::string> files;  // as given
  std::string recorded;  // what the outputs record: "shipped:NAME", or the files' absolute paths joined by commas
};

// BadInput naming --model when the list has an empty name.
ModelChoice model_choice(const Args& a);
// BadInput naming --model and the file when one of the files does not exist.
void check_model_files(const ModelChoice& c);

// Loads the chosen models on `be` (printing which, for the shipped one).
std::vector<std::unique_ptr<model::RatBodyFormer>> load_models(const ModelChoice& c, Backend& be, const std::string& command);

}  // namespace ratbody::cli

#include "cli/model_options.hpp"

#include <cstdio>
#include <filesystem>
#include <sstream>

#include "ratbody/model/checkpoint.hpp"
#include "ratbody/model/shipped_model.hpp"

namespace ratbody::cli {
namespace fs = std::filesystem;

void add_model_option(Args& a) {
  a.option("model", "",
           "model file from `ratbody train` (default: the shipped pretrained model, assets/models/MODEL_CARD.md); A,B,...: an "
           "ensemble, whose mean is the prediction and whose spread (RMS distance of the models from the mean) is written as spread_mm");
}

ModelChoice model_choice(const Args& a) {
  ModelChoice c;
  c.shipped = !a.given("model");
  if (c.shipped) {
    c.recorded = "shipped:" + model::shipped_model_name();
    return c;
  }
  std::stringstream list(a.str("model"));
  for (std::string f; std::getline(list, f, ',');) {
    if (f.empty()) throw BadInput("--model " + a.str("model") + ": an empty name in the list");
    c.files.push_back(f);
  }
  if (c.files.empty()) throw BadInput("--model: no model file given");
  for (const auto& f : c.files) c.recorded += (c.recorded.empty() ? "" : ",") + fs::absolute(f).lexically_normal().string();
  return c;
}

void check_model_files(const ModelChoice& c) {
  for (const auto& f : c.files)
    if (!fs::is_regular_file(f)) throw BadInput("--model " + f + ": no such file");
}

std::vector<std::unique_ptr<model::RatBodyFormer>> load_models(const ModelChoice& c, Backend& be, const std::string& command) {
  std::vector<std::unique_ptr<model::RatBodyFormer>> members;
  if (c.shipped) {
    std::printf("%s: no --model: the shipped model %s (simulated rats; assets/models/MODEL_CARD.md says how well it does)\n",
                command.c_str(), model::shipped_model_name().c_str());
    members.push_back(model::load_shipped_model(be));
  }
  for (const auto& f : c.files) {
    members.push_back(model::load_checkpoint(f, be));
    const auto& first = members.front()->canonical(), &m = members.back()->canonical();
    if (m.keypoint_names != first.keypoint_names)
      throw BadInput("--model " + f + ": its keypoints differ from those of " + c.files.front() +
                     " (an ensemble's models share keypoints and points)");
    if (m.point_names != first.point_names)
      throw BadInput("--model " + f + ": its points differ from those of " + c.files.front() +
                     " (an ensemble's models share keypoints and points)");
  }
  return members;
}

}  // namespace ratbody::cli

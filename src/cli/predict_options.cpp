#include "cli/predict_options.hpp"

#include <filesystem>

#include "cli/new_rat_options.hpp"
#include "cli/smoothing_choice.hpp"

namespace ratbody::cli {

void add_keypoint_reading_options(Args& a) {
  a.option("format", "auto", "auto | ratbody | anipose | dannce | sleap | dlc")
      .option("map", "", "keypoint map (JSON, assets/maps/) naming which of the file's points is which keypoint")
      .option("units", "auto", "auto (check the file is in mm) | mm | cm | m (convert)")
      .option("up", "auto", "auto (check +z is up) | +z | -z | +y | -y | +x | -x (the file's up axis)")
      .option("frames", "", "A:B: only the frames numbered A to B-1 (as the file numbers them; ':B' and 'A:' too)")
      .option("min-score", "0", "points scored below this are missing")
      .option("track", "0", "sleap-anipose: which track")
      .option("session", "", "ratbody dataset: which session")
      .option("individual", "", "the rat: a ratbody dataset's individual, or a name for this rat (default: rat)");
}

void add_prediction_options(Args& a) {
  a.option("floor", "paws", "with meshes, the floor the surface may not go more than 2 mm through: paws (the lowest observed "
                            "paw of each frame) | none | a height Z in mm (+z up)");
  a.boolean("novelty-gate", false, "on frames whose pose is further from the model's training poses than its validation frames were "
                                    "(flagged in novelty.csv either way), fade the network's correction of a ridge initial guess out "
                                    "and give the ridge's points (models trained with --initial-guess ridge; docs/model.md)");
  add_new_rat_option(a);
  add_smoothing_option(a);
}

PredictSettings predict_settings_from(const Args& a, const ModelChoice& models, bool meshes) {
  PredictSettings st;
  st.model_path = models.recorded;
  st.meshes = meshes;
  st.smoothing = smoothing_request(a, a.command());
  st.guises = a.on("new-rat-per-point");
  st.novelty_gate = a.on("novelty-gate");
  st.floor = parse_floor(a.str("floor"), a.command());
  if (a.given("frames")) st.frames = parse_frame_range(a.str("frames"));
  st.format = io::parse_keypoint_format(a.str("format"));
  st.read.units = io::parse_units(a.str("units"));
  st.read.up = io::parse_up_axis(a.str("up"));
  st.read.min_score = a.number("min-score");
  st.read.track = static_cast<int>(a.integer_in("track", 0, 1000000));
  st.read.session = a.str("session");
  st.read.individual = a.str("individual");
  st.rat = st.read.individual.empty() ? "rat" : st.read.individual;
  if (a.given("map")) {
    st.map_path = std::filesystem::absolute(a.str("map")).lexically_normal().string();
    st.map = io::read_keypoint_map(a.str("map"));
  }
  st.request = {{"model", st.model_path},
                {"map", st.map_path},
                {"format", a.str("format")},
                {"units", a.str("units")},
                {"up", a.str("up")},
                {"frames", a.str("frames")},
                {"min_score", a.str("min-score")},
                {"track", a.str("track")},
                {"session", st.read.session},
                {"individual", st.rat},
                {"meshes", st.meshes},
                {"floor", a.str("floor")},
                {"new_rat_guises", st.guises ? 1 : 0},
                {"smooth_keypoints", a.str("smooth-keypoints")},
                {"backend", a.str("backend")}};
  return st;
}

}  // namespace ratbody::cli

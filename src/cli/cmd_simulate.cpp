// ratbody simulate: write a simulated RatDome dataset, or a contact sheet of one frame.
#include <unistd.h>

#include <cstdio>

#include "cli/args.hpp"
#include "cli/command.hpp"
#include "ratbody/sim/reference_template.hpp"
#include "ratbody/sim/simulate.hpp"

namespace ratbody::cli {
namespace {

int run(const std::vector<std::string>& argv) {
  Args a("simulate", "Simulate the 15-camera RatDome and write a dataset (docs/dataset-format.md).");
  a.required_option("out", "output folder: the dataset (with --contact-sheet: the PNG file to write; with --template: the folder for the template)")
      .option("preset", "small", "small (2 rats, 7 and 11 weeks, short sessions) or paper (the paper's 5 rats)")
      .option("seed", "1", "seed of every random choice; the same seed gives the same bytes")
      .option("resolution", "", "WxH of the cameras (default: 160x120 small, 640x480 paper)")
      .flag("images", "write colour images besides the masks")
      .flag("depth", "write depth maps (OpenEXR, mm along the optical axis, 0 off the rat)")
      .option("keypoint-noise", "0", "per-axis standard deviation of keypoint noise, mm (0: ground truth)")
      .option("keypoint-dropout", "0", "keypoint detector failures, 0..1: missing with this chance times (1 + share of cameras that do not see it); always when under 2 see it")
      .option("frames", "", "frames per session instead of the preset's")
      .option("contact-sheet", "", "draw the 15 views of this frame of the first session into --out (PNG)")
      .flag("template", "write the template rat in its reference pose into --out (what assets/template/ ships)");
  if (!a.parse(argv)) return kExitOk;
  sim::SimulateOptions o;
  o.out = a.str("out");
  if (a.on("template")) {
    sim::write_reference_template(o.out);
    std::printf("wrote %s/rat_reference_pose.ply and rat_reference_keypoints.csv\n", o.out.c_str());
    return kExitOk;
  }
  o.preset = a.str("preset");
  const long seed = a.integer_in("seed", 0, 1L << 40);
  o.seed = static_cast<std::uint64_t>(seed);
  if (a.given("resolution")) {
    int w = 0, h = 0;
    char x = 0, extra = 0;
    if (std::sscanf(a.str("resolution").c_str(), "%d%c%d%c", &w, &x, &h, &extra) != 3 || x != 'x' || w < 16 || h < 16 || w > 8192 || h > 8192)
      throw BadInput("simulate: --resolution expects WxH (16..8192), got '" + a.str("resolution") + "'");
    o.width = w, o.height = h;
  }
  o.images = a.on("images");
  o.depth = a.on("depth");
  o.keypoint_noise_mm = a.number_in("keypoint-noise", 0, 1e6);
  o.keypoint_dropout = a.number_in("keypoint-dropout", 0, 1);
  if (a.given("frames")) o.frames = static_cast<int>(a.integer_in("frames", 1, 1000000));
  if (a.given("contact-sheet")) {
    const long frame = a.integer_in("contact-sheet", 0, 100000000);
    sim::contact_sheet(o, static_cast<int>(frame), o.out);
    std::printf("wrote %s\n", o.out.c_str());
    return kExitOk;
  }
  bool tty = isatty(fileno(stderr));
  o.progress = [tty](double frac, const std::string& what) {
    if (!tty) return;
    int n = static_cast<int>(frac * 40);
    std::fprintf(stderr, "\r[%s%s] %3d%% %-32s", std::string(n, '#').c_str(), std::string(40 - n, ' ').c_str(),
                 static_cast<int>(frac * 100), what.c_str());
    if (frac >= 1.0) std::fputc('\n', stderr);
  };
  sim::SimulateSummary s = sim::simulate(o);
  std::printf("wrote %s: %d individuals, %d frames, %d keypoint rows, %d marker rows, %d masks, %d images, %d depth maps\n",
              o.out.c_str(), s.individuals, s.frames, s.keypoint_rows, s.marker_rows, s.masks, s.images, s.depths);
  if (s.truth_marker_rows > 0)
    std::printf("  and %d truth marker rows (truth_markers.csv: where the beaded rats' markers are on the rats without beads)\n",
                s.truth_marker_rows);
  return kExitOk;
}

const CommandRegistration reg("simulate", {"simulate the RatDome and write a dataset", run});

}  // namespace
}  // namespace ratbody::cli

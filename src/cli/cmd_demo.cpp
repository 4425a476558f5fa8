// `ratbody demo`: the main job of `make demo` on built-in data. The device list and the kernel self-check,
// then the pipeline a lab runs: simulate the small preset (with colour images), train RatBodyFormer on D1-a,
// evaluate it on D1-a's test frames against the baselines, predict on the test keypoints, train GaussianRat on a
// few frames and views of one rat and render a frame it has not seen from a view it was not trained on, and say
// where everything is.
#include <chrono>
#include <cstdio>
#include <filesystem>

#include "cli/args.hpp"
#include "cli/backend_choice.hpp"
#include "cli/command.hpp"
#include "cli/devices.hpp"

namespace ratbody::cli {
namespace {
namespace fs = std::filesystem;

int step(const char* title, const std::string& name, const std::vector<std::string>& args) {
  std::printf("\n== %s: ratbody %s", title, name.c_str());
  for (const auto& a : args) std::printf(" %s", a.c_str());
  std::printf("\n");
  std::fflush(stdout);
  const auto t0 = std::chrono::steady_clock::now();
  const int rc = commands().at(name).run(args);
  std::printf("(%s: %.1f s)\n", name.c_str(), std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  return rc;
}

int run(const std::vector<std::string>& argv) {
  Args args("demo", "The main job on built-in data: devices, kernel self-check, simulate, train, evaluate, predict, GaussianRat.");
  args.option("device", "", "index or name substring of the device (default: $RATBODY_DEVICE, else the best)")
      .option("seed", "1", "seed of the self-check, the simulation and the training")
      .option("out", "demo-output", "output folder (created): the dataset, the model, the report, the predictions and the renders")
      .option("epochs", "40", "training epochs")
      .option("backend", "vk", "vk (the Vulkan kernels, on the GPU) or ref (the CPU references), for every step");
  if (!args.parse(argv)) return kExitOk;
  backend_name(args);
  const uint64_t self_check_seed = static_cast<uint64_t>(args.integer_in("seed", 1, 1L << 40));
  args.integer_in("epochs", 1, 1000000);
  print_devices(args.str("device"));
  std::printf("\n");
  if (print_selfcheck(args.str("device"), self_check_seed)) return kExitInternal;
  const fs::path out = args.str("out");
  const std::string data = (out / "data").string(), model = (out / "model.safetensors").string();
  const std::string report = (out / "report").string(), pred = (out / "predictions").string();
  const std::string gaussians = (out / "gaussians.safetensors").string(), renders = (out / "renders").string();
  const std::string seed = args.str("seed"), device = args.str("device"), backend = args.str("backend");
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<std::string> dev = {"--backend", backend};
  if (!device.empty()) dev.insert(dev.end(), {"--device", device});
  auto with = [&](std::vector<std::string> a) {
    a.insert(a.end(), dev.begin(), dev.end());
    return a;
  };
  int rc = step("1/6 simulate the small preset", "simulate", {"--out", data, "--preset", "small", "--seed", seed, "--images"});
  // A compact network (d = 64, 4 heads, 2 + 2 layers) so the demo trains in minutes on two cores; two copies of
  // each training frame with keypoint noise (up to 8 mm) make it robust to a detector's errors.
  if (!rc)
    rc = step("2/6 train on D1-a", "train",
              with({"--data", data, "--split", "D1-a", "--out", model, "--epochs", args.str("epochs"), "--seed", seed,
                    "--width", "64", "--heads", "4", "--layers", "2", "--hidden", "256", "--rat-fit-every", "10",
                    "--augment-noise", "8"}));
  if (!rc) rc = step("3/6 evaluate on D1-a's test frames", "eval", with({"--model", model, "--data", data, "--split", "D1-a", "--out", report}));
  if (!rc)
    rc = step("4/6 predict from the dataset's keypoints", "predict",
              with({"--model", model, "--keypoints", data, "--session", "s07w", "--individual", "rat_7w", "--out", pred, "--meshes"}));
  // GaussianRat, briefly (a few hundred steps: a look at the pipeline, not its quality; docs/RESULTS.md has that):
  // even views of frames 0-9 to train on, an odd view of frame 20 to render.
  if (!rc)
    rc = step("5/6 train GaussianRat on frames 0-9 of s07w, six views", "splat",
              with({"train", "--data", data, "--model", model, "--session", "s07w", "--frames", "0:9", "--train-cameras",
                    "0,2,4,6,8,10", "--iterations", "300", "--seed", seed, "--out", gaussians}));
  if (!rc)
    rc = step("6/6 render frame 20 from a view it was not trained on", "render",
              with({"--gaussians", gaussians, "--model", model, "--keypoints", data, "--session", "s07w", "--individual",
                    "rat_7w", "--calibration", data + "/calibration.toml", "--camera", "cam01", "--frames", "20:20",
                    "--out", renders}));
  if (rc) return rc;
  std::printf("\ndemo: done in %.0f s. Report: %s/report.md, histogram: %s/histogram.png; predictions: %s; GaussianRat render: %s\n",
              std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), report.c_str(), report.c_str(),
              pred.c_str(), renders.c_str());
  return kExitOk;
}
CommandRegistration reg("demo", {"the main job of `make demo`: simulate, train, evaluate, predict, GaussianRat on built-in data", run});
}  // namespace
}  // namespace ratbody::cli

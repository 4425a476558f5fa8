// ratbody experiment paper: the paper's experiments on the simulator's data (issue 6, docs/RESULTS.md):
// D1-a..d and D2-a..b trained and evaluated against the ARAP initial guess and the template fit; on D1-a also
// keypoint noise of 3 and 8 mm and the normalisation ablation; D3 (unseen ages) where the preset has it.
// Writes OUT/RESULTS.md with a table per experiment, and every report (with its histogram) under OUT/.
#include <chrono>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "cli/args.hpp"
#include "cli/backend_choice.hpp"
#include "cli/command.hpp"
#include "ratbody/atomic_file.hpp"
#include "ratbody/error.hpp"
#include "ratbody/data/dataset.hpp"

namespace ratbody::cli {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

int call(const std::string& name, const std::vector<std::string>& args) {
  std::printf("\n== ratbody %s", name.c_str());
  for (const auto& a : args) std::printf(" %s", a.c_str());
  std::printf("\n");
  std::fflush(stdout);
  return commands().at(name).run(args);
}

// Method name → overall figures of a report.json; per_rat (if given) receives method → rat → figures.
std::map<std::string, json> read_report(const fs::path& dir, std::map<std::string, json>* per_rat = nullptr) {
  std::ifstream f(dir / "report.json");
  if (!f) throw InputError((dir / "report.json").string() + ": missing after eval");
  const json j = json::parse(f);
  std::map<std::string, json> out;
  for (const auto& m : j.at("methods")) {
    out[m.at("name").get<std::string>()] = m.at("overall");
    if (per_rat) (*per_rat)[m.at("name").get<std::string>()] = m.at("per_rat");
  }
  return out;
}

// The worst-window and train / validation figures of a report.json: "model / ridge / ARAP" on the model's worst
// window, and "train / val" of a method.
json read_report_json(const fs::path& dir) {
  std::ifstream f(dir / "report.json");
  if (!f) throw InputError((dir / "report.json").string() + ": missing after eval");
  return json::parse(f);
}
std::string on_worst_window(const json& j, const std::vector<std::string>& methods) {
  std::string out;
  for (const auto& name : methods)
    for (const auto& m : j.at("methods"))
      if (m.at("name") == name) {
        char b[32];
        std::snprintf(b, sizeof b, "%.2f", m.at("on_first_method_worst_window_mm").get<double>());
        out += (out.empty() ? "" : " / ") + std::string(b);
      }
  return out;
}
std::string train_val(const json& j, const std::string& method) {
  std::string tr = "–", va = "–";
  for (const auto& o : j.at("other_frames")) {
    if (o.at("method") != method) continue;
    char b[32];
    std::snprintf(b, sizeof b, "%.2f", o.at("mean_mm").get<double>());
    (o.at("frames").get<std::string>().rfind("training", 0) == 0 ? tr : va) = b;
  }
  return tr + " / " + va;
}

std::string mm(const json& o, const char* key) {
  char b[32];
  std::snprintf(b, sizeof b, "%.2f", o.at(key).get<double>());
  return b;
}

int run(const std::vector<std::string>& argv) {
  Args a("experiment", "Run the paper's experiments on simulated data and write OUT/RESULTS.md.");
  a.required_option("out", "output folder (created): RESULTS.md, the models, the reports (and data/, the simulated dataset)")
      .option("preset", "paper", "simulator preset: paper (all five rats) or small (D1 and D2 only)")
      .option("data", "", "use this dataset instead of simulating one")
      .option("seed", "1", "seed of the simulation and the training")
      .option("epochs", "40", "training epochs per split")
      .option("network", "compact", "compact (width 64, 4 heads, 2+2 layers, FFN 256: train's defaults) or full (the paper's: width 128, 8 heads, 3+3, FFN 512)")
      .option("splits", "D1-a,D1-b,D1-c,D1-d,D2-a,D2-b,D3", "the splits to run (comma-separated; the noise and ablation rows come with D1-a)");
  add_backend_options(a, "ref", "; ref by default here, unlike train and eval (vk): the set's many small trainings run fastest on the CPU path");
  // `ratbody experiment paper ...`: the experiment set is the first word (only "paper" exists).
  std::vector<std::string> rest = argv;
  if (!rest.empty() && rest[0] == "paper") rest.erase(rest.begin());
  else if (!rest.empty() && rest[0].rfind("--", 0) != 0) throw BadInput("experiment: unknown experiment set '" + rest[0] + "' (known: paper)");
  if (!a.parse(rest)) return kExitOk;
  backend_name(a);
  a.integer_in("epochs", 1, 1000000);
  a.integer_in("seed", 1, 1L << 40);
  if (a.str("network") != "full" && a.str("network") != "compact")
    throw BadInput("experiment: --network must be compact or full, got '" + a.str("network") + "'");
  const fs::path out = a.str("out");
  fs::create_directories(out);
  // RESULTS.md says the run is whole: an earlier run's must not stand beside this run's models until it ends.
  fs::remove(out / "RESULTS.md");
  remove_stale_temporaries((out / "RESULTS.md").string());
  const auto t0 = std::chrono::steady_clock::now();
  std::string data = a.str("data");
  if (data.empty()) {
    data = (out / "data").string();
    if (int rc = call("simulate", {"--out", data, "--preset", a.str("preset"), "--seed", a.str("seed")})) return rc;
  }
  const data::Dataset d = data::read_dataset(data);
  std::set<std::string> wanted;
  {
    std::stringstream ss(a.str("splits"));
    for (std::string s; std::getline(ss, s, ',');)
      if (!s.empty()) wanted.insert(s);
    for (const auto& s : wanted)
      if (!d.splits.count(s) && s != "D3") throw BadInput("experiment: --splits names '" + s + "', which " + data + "/splits.json does not have");
  }
  std::vector<std::string> net = a.str("network") == "full"
                                     ? std::vector<std::string>{"--width", "128", "--heads", "8", "--layers", "3", "--hidden", "512"}
                                     : std::vector<std::string>{"--width", "64", "--heads", "4", "--layers", "2", "--hidden", "256"};
  auto train = [&](const std::string& split, const std::string& name, std::vector<std::string> extra) {
    std::vector<std::string> args = {"--data", data, "--split", split, "--out", (out / (name + ".safetensors")).string(),
                                     "--epochs", a.str("epochs"), "--seed", a.str("seed"), "--rat-fit-every", "10", "--augment-noise", "8",
                                     "--backend", a.str("backend")};
    if (a.given("device")) args.insert(args.end(), {"--device", a.str("device")});
    args.insert(args.end(), net.begin(), net.end());
    args.insert(args.end(), extra.begin(), extra.end());
    return call("train", args);
  };
  auto evaluate = [&](const std::string& split, const std::string& model, const std::string& report, std::vector<std::string> extra,
                      std::map<std::string, json>* per_rat = nullptr) {
    std::vector<std::string> args = {"--model", (out / (model + ".safetensors")).string(), "--data", data, "--split", split,
                                     "--out", (out / report).string(), "--backend", a.str("backend")};
    if (a.given("device")) args.insert(args.end(), {"--device", a.str("device")});
    args.insert(args.end(), extra.begin(), extra.end());
    if (int rc = call("eval", args)) throw std::runtime_error("experiment: eval failed (exit " + std::to_string(rc) + ")");
    return read_report(out / report, per_rat);
  };
  const char* kModel = "RatBodyFormer";
  const char* kArap = "ARAP initial guess";
  const char* kTemplate = "template fit (MAMMAL-style)";
  const char* kRidge = "ridge (body frame)";
  const char* kPosedClean = "clean-keypoint prediction, posed by the noisy keypoints";  // eval, with --keypoint-noise
  std::ostringstream md;
  md << "# The paper's experiments on simulated data\n\n`ratbody experiment paper --out " << out.string()
     << (a.str("data").empty() ? " --preset " + a.str("preset") : " --data " + a.str("data")) << " --epochs " << a.str("epochs") << " --network " << a.str("network") << " --seed " << a.str("seed")
     << " --splits " << a.str("splits") << " --backend " << a.str("backend") << "` (training: every frame plus two copies with keypoint noise up to 8 mm; dataset " << data << ").\n\nMean / median / 90th percentile L2 error in mm "
     << "over every labelled marker observation of the split's test frames.\n\n";

  // D1 and D2: one model per split.
  md << "## D1 (one rat) and D2 (two rats)\n\nThe ridge is a linear regression from the keypoints in a body frame (origin the "
        "tail base, x the floor-projected tail-to-nose direction, z up), fitted on the split's training frames with λ chosen "
        "on its validation frames. Worst window: mean over the 50 consecutive test frames where RatBodyFormer does worst, "
        "for it / the ridge / the ARAP guess on those frames. Train / val: mean L2 on (up to 400 of) the training frames "
        "and on the validation frames.\n\n"
     << "| split | RatBodyFormer | ARAP initial guess | ridge (body frame) | template fit | model / ARAP | model / ridge | "
        "worst window: model / ridge / ARAP | model train / val | ridge train / val |\n"
     << "|---|---|---|---|---|---|---|---|---|---|\n";
  std::map<std::string, std::map<std::string, json>> results;
  for (const char* split : {"D1-a", "D1-b", "D1-c", "D1-d", "D2-a", "D2-b"}) {
    if (!d.splits.count(split) || !wanted.count(split)) continue;
    if (int rc = train(split, split, {})) return rc;
    auto r = evaluate(split, split, std::string("report_") + split, {});
    results[split] = r;
    auto cell = [&](const char* m) {
      return r.count(m) ? mm(r[m], "mean_mm") + " / " + mm(r[m], "median_mm") + " / " + mm(r[m], "p90_mm") : std::string("–");
    };
    char ratio[32], ratio_ridge[64];
    std::snprintf(ratio, sizeof ratio, "%.2f", r[kModel].at("mean_mm").get<double>() / r[kArap].at("mean_mm").get<double>());
    const double vs_ridge = r[kModel].at("mean_mm").get<double>() / r[kRidge].at("mean_mm").get<double>();
    std::snprintf(ratio_ridge, sizeof ratio_ridge, "%.2f%s", vs_ridge, vs_ridge > 1 ? " (loses to the linear model)" : "");
    const json rj = read_report_json(out / (std::string("report_") + split));
    md << "| " << split << " | " << cell(kModel) << " | " << cell(kArap) << " | " << cell(kRidge) << " | " << cell(kTemplate) << " | "
       << ratio << " | " << ratio_ridge << " | " << on_worst_window(rj, {kModel, kRidge, kArap}) << " | " << train_val(rj, kModel)
       << " | " << train_val(rj, kRidge) << " |\n";
  }
  // Keypoint noise and the normalisation ablation on D1-a.
  if (results.count("D1-a")) {
    md << "\n## Keypoint noise (D1-a; Gaussian noise per axis added to the test keypoints)\n\n"
       << "The column \"clean prediction posed by the noisy keypoints\" is a reference, not a method: the prediction from the clean keypoints, moved by the rigid "
          "motion that best maps the clean keypoints onto the noisy ones. Its rise is what the pose's uncertainty alone "
          "costs a method that takes its pose from the noisy keypoints.\n\n"
       << "The last two columns smooth each keypoint's track in time before predicting (`--smooth-keypoints auto`: a local "
          "parabola, Gaussian σ per keypoint by leave-one-out cross-validation on the noisy test tracks themselves, no "
          "ground truth; the simulated noise is independent from frame to frame, as that choice assumes).\n\n"
       << "| noise | RatBodyFormer | ARAP initial guess | ridge (body frame) | template fit | model: rise over 0 mm | clean prediction posed by the noisy keypoints: rise "
          "| RatBodyFormer, keypoints smoothed in time | smoothed: rise over 0 mm |\n"
       << "|---|---|---|---|---|---|---|---|---|\n";
    const double base = results["D1-a"][kModel].at("mean_mm").get<double>();
    for (const char* n : {"0", "3", "8"}) {
      auto r = std::string(n) == "0" ? results["D1-a"] : evaluate("D1-a", "D1-a", std::string("report_D1-a_noise") + n, {"--keypoint-noise", n});
      auto sm = evaluate("D1-a", "D1-a", std::string("report_D1-a_noise") + n + "_smoothed",
                         {"--keypoint-noise", n, "--smooth-keypoints", "auto", "--no-template-fit"});
      auto rise = [&](const json& m) {
        char b[32];
        std::snprintf(b, sizeof b, "%+.2f mm", m.at("mean_mm").get<double>() - base);
        return std::string(b);
      };
      md << "| " << n << " mm | " << mm(r[kModel], "mean_mm") << " | " << mm(r[kArap], "mean_mm") << " | "
         << (r.count(kRidge) ? mm(r[kRidge], "mean_mm") : "–") << " | " << (r.count(kTemplate) ? mm(r[kTemplate], "mean_mm") : "–") << " | " << rise(r[kModel]) << " | "
         << (r.count(kPosedClean) ? rise(r[kPosedClean]) : "–") << " | " << mm(sm[kModel], "mean_mm") << " | " << rise(sm[kModel]) << " |\n";
    }
    md << "\n## Normalisation ablation (D1-a)\n\n| model | mean | median | p90 |\n|---|---|---|---|\n";
    if (int rc = train("D1-a", "D1-a_no_rotate", {"--no-rotate"})) return rc;
    auto r = evaluate("D1-a", "D1-a_no_rotate", "report_D1-a_no_rotate", {});
    md << "| with normalisation (face to +x) | " << mm(results["D1-a"][kModel], "mean_mm") << " | "
       << mm(results["D1-a"][kModel], "median_mm") << " | " << mm(results["D1-a"][kModel], "p90_mm") << " |\n"
       << "| without the rotation (θ = 0) | " << mm(r[kModel], "mean_mm") << " | " << mm(r[kModel], "median_mm") << " | "
       << mm(r[kModel], "p90_mm") << " |\n";
  }
  if (!wanted.count("D3")) {
    md << "\n## D3 (unseen ages)\n\nNot run (not in --splits).\n";
  } else if (d.splits.count("D3") && data::read_truth_markers(data, d).empty()) {
    md << "\n## D3 (unseen ages)\n\nNot measured: the dataset has no `truth_markers.csv` (the simulator's evaluation-only "
          "ground truth for the rats without beads), so the 5 and 14 week rats' test frames cannot be scored.\n";
  } else if (d.splits.count("D3")) {
    // Trained on every frame of the 7, 9 and 11 week rats, half of them each epoch as new rats would enter
    // (--new-rat-practice: at 40 epochs, in guises, 4.59 mm without the round against 4.88 without practice,
    // docs/RESULTS.md session 10);
    // scored on the 5 and 14 week rats against the simulator's ground truth of the training rats' bead places on
    // their skins, with and without test-time optimisation.
    if (int rc = train("D3", "D3", {"--new-rat-practice", "0.5"})) return rc;
    std::map<std::string, json> rats_tto, rats_none, rats_mean;
    auto with = evaluate("D3", "D3", "report_D3", {}, &rats_tto);
    auto without = evaluate("D3", "D3", "report_D3_no_tto", {"--new-rat-fit-steps", "0", "--no-template-fit"}, &rats_none);
    // What the guises add: every point predicted with the met rats' mean C, T (the start) instead.
    auto mean = evaluate("D3", "D3", "report_D3_mean_start", {"--new-rat-fit-steps", "0", "--no-template-fit", "--no-new-rat-per-point"},
                         &rats_mean);
    md << "\n## D3 (unseen ages: trained on the 7, 9 and 11 week rats, tested on the 5 and 14 week rats)\n\n"
       << "Trained with `--new-rat-practice 0.5` (each epoch half the frames enter with the C, T a new rat starts "
          "from). A new rat's points are predicted in its met rats' guises (each with the C, T of the rat that carries "
          "its bead, at the new rat's size; `--new-rat-per-point`, the default). Ground truth: `truth_markers.csv`, the "
          "training rats' bead places on the unseen rats' skins, observed like beads (seen by two cameras or more, about "
          "1 mm triangulation noise). Mean / median / p90 in mm.\n\n"
       << "| rat | RatBodyFormer, test-time optimised | RatBodyFormer, no test-time round | no round, every point with the met rats' mean C, T (`--no-new-rat-per-point`) | ARAP initial guess | ridge (body frame) | template fit |\n"
       << "|---|---|---|---|---|---|---|\n";
    auto cell = [&](std::map<std::string, json>& per_rat, const char* m, const std::string& rat) {
      if (!per_rat.count(m) || !per_rat[m].contains(rat)) return std::string("–");
      const json& r = per_rat[m];
      return mm(r.at(rat), "mean_mm") + " / " + mm(r.at(rat), "median_mm") + " / " + mm(r.at(rat), "p90_mm");
    };
    for (const auto& item : rats_tto[kModel].items()) {
      const std::string rat = item.key();
      md << "| " << rat << " | " << cell(rats_tto, kModel, rat) << " | " << cell(rats_none, kModel, rat) << " | "
         << cell(rats_mean, kModel, rat) << " | " << cell(rats_tto, kArap, rat) << " | " << cell(rats_tto, kRidge, rat) << " | "
         << cell(rats_tto, kTemplate, rat) << " |\n";
    }
    auto all = [&](const json& r) { return mm(r, "mean_mm") + " / " + mm(r, "median_mm") + " / " + mm(r, "p90_mm"); };
    md << "| all | " << all(with[kModel]) << " | " << all(without[kModel]) << " | " << all(mean[kModel])
       << " | " << mm(with[kArap], "mean_mm") << " | " << (with.count(kRidge) ? mm(with[kRidge], "mean_mm") : "–") << " | " << (with.count(kTemplate) ? mm(with[kTemplate], "mean_mm") : "–") << " |\n";
    // The seen ages' error: the D2-a model (the 7 and 11 week rats) on its own held-out test frames.
    if (results.count("D2-a")) {
      char ratio[160];
      const double seen = results["D2-a"][kModel].at("mean_mm").get<double>();
      std::snprintf(ratio, sizeof ratio, "%.2f (test-time optimised), %.2f (without), %.2f (without, the met rats' mean)",
                    with[kModel].at("mean_mm").get<double>() / seen, without[kModel].at("mean_mm").get<double>() / seen,
                    mean[kModel].at("mean_mm").get<double>() / seen);
      md << "\nAgainst the seen ages (D2-a's test mean, " << mm(results["D2-a"][kModel], "mean_mm") << " mm): unseen / seen = " << ratio << ".\n";
    }
  } else {
    md << "\n## D3 (unseen ages)\n\nNot in this preset (only `--preset paper` has the 5, 9 and 14 week rats).\n";
  }
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  md << "\nWall time " << int(secs / 60) << " min " << int(secs) % 60 << " s. Each report (report.md, histogram.png) is in "
     << out.string() << "/report_*.\n";
  const fs::path results_md = out / "RESULTS.md";
  write_file_atomically(results_md.string(), [&](std::ostream& f) { f << md.str(); });
  std::printf("\nexperiment: wrote %s\n%s", results_md.c_str(), md.str().c_str());
  return kExitOk;
}

const CommandRegistration registration("experiment", {"the paper's experiments on simulated data, into RESULTS.md", run});

}  // namespace
}  // namespace ratbody::cli

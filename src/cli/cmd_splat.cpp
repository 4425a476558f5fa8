// ratbody splat train | eval | export: GaussianRat (Gaussians bound to RatBodyFormer's dense surface) and the
// one-scene 3DGS baseline, trained on a dataset's colour images, evaluated on held-out views and frames, exported as
// a standard 3DGS .ply (docs/gaussianrat.md).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "cli/args.hpp"
#include "cli/backend_choice.hpp"
#include "cli/command.hpp"
#include "ratbody/atomic_file.hpp"
#include "ratbody/data/dataset.hpp"
#include "ratbody/error.hpp"
#include "ratbody/model/checkpoint.hpp"
#include "ratbody/model/frames.hpp"
#include "ratbody/splat/camera.hpp"
#include "ratbody/splat/ply.hpp"
#include "ratbody/splat/surfaces.hpp"
#include "ratbody/splat/train.hpp"

namespace ratbody::cli {
namespace {
namespace fs = std::filesystem;
using namespace ratbody::splat;

std::pair<int, int> frame_range(const std::string& text, const std::string& option) {
  const auto colon = text.find(':');
  try {
    if (colon == std::string::npos) {
      size_t used = 0;
      const int f = std::stoi(text, &used);
      if (used != text.size()) throw std::invalid_argument(text);
      return {f, f};
    }
    size_t u1 = 0, u2 = 0;
    const std::string a = text.substr(0, colon), b = text.substr(colon + 1);
    const int first = std::stoi(a, &u1), last = std::stoi(b, &u2);
    if (u1 != a.size() || u2 != b.size() || last < first) throw std::invalid_argument(text);
    return {first, last};
  } catch (const std::exception&) {
    throw BadInput("--" + option + ": '" + text + "' is not a frame or a range A:B (inclusive, A ≤ B)");
  }
}

// Camera names from "all", names or indices, comma-separated.
std::vector<std::string> camera_names(const std::string& list, const data::Calibration& cal, const std::string& option) {
  std::vector<std::string> out;
  if (list == "all") {
    for (const auto& c : cal.cameras) out.push_back(c.name);
    return out;
  }
  std::stringstream ss(list);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (item.empty()) continue;
    bool found = false;
    for (const auto& c : cal.cameras)
      if (c.name == item) out.push_back(c.name), found = true;
    if (!found && std::all_of(item.begin(), item.end(), ::isdigit)) {
      const size_t i = std::stoul(item);
      if (i < cal.cameras.size()) out.push_back(cal.cameras[i].name), found = true;
    }
    if (!found) throw BadInput("--" + option + ": no camera '" + item + "' in the calibration");
  }
  if (out.empty()) throw BadInput("--" + option + ": no cameras given");
  return out;
}

struct Loaded {
  data::Dataset dataset;
  std::string dir;
  std::map<std::string, CameraView> cams;
};

Loaded load_dataset(const std::string& dir, const std::vector<std::string>& cams, double scale) {
  Loaded l;
  l.dir = dir;
  l.dataset = data::read_dataset(dir);
  if (!l.dataset.calibration) throw BadInput(dir + ": the dataset has no calibration.toml");
  const std::string cal = (fs::path(dir) / "calibration.toml").string();
  CameraView::Options o;
  o.scale = scale;
  for (const auto& name : cams) l.cams.emplace(name, CameraView(find_camera(*l.dataset.calibration, name, cal), o, cal));
  return l;
}

// The frames of the session in [first, last] (one rat's), with keypoints; BadInput naming --frames when none.
std::vector<model::Frame> session_frames(const data::Dataset& d, const std::string& session, std::pair<int, int> range) {
  std::vector<model::Frame> out;
  for (auto& f : model::dataset_frames(d))
    if (f.session == session && f.frame >= range.first && f.frame <= range.second) out.push_back(std::move(f));
  if (out.empty())
    throw BadInput("--session " + session + " --frames " + std::to_string(range.first) + ":" + std::to_string(range.second) +
                   ": no frames with keypoints there");
  return out;
}

struct ViewData {
  SplatView view;
  int frame_number = 0;
  std::string camera;
  Box box;  // the rat's dilated mask box in the undistorted image (empty without a mask)
};

// Undistorted image (and mask box) of one frame in one camera. A missing image: BadInput naming the file.
ViewData load_view(const Loaded& l, const std::string& session, const std::string& cam, int frame_number,
                   int frame_index, int margin) {
  const CameraView& cv = l.cams.at(cam);
  const std::string path = data::frame_image_path(l.dir, "images", session, cam, frame_number);
  if (!fs::exists(path)) throw BadInput(path + ": no image for frame " + std::to_string(frame_number) + " (--frames)");
  ViewData v;
  v.view.frame = frame_index;
  v.view.camera = cv.pinhole();
  v.view.image = cv.undistort(read_image(path, cv.source_width(), cv.source_height()), path).rgb;
  v.view.name = session + "/" + cam + "/" + std::to_string(frame_number);
  v.frame_number = frame_number;
  v.camera = cam;
  const std::string mpath = data::frame_image_path(l.dir, "masks", session, cam, frame_number);
  if (fs::exists(mpath)) {
    const auto mask = cv.undistort_mask(read_mask(mpath, cv.source_width(), cv.source_height()), cv.source_width(),
                                        cv.source_height(), mpath);
    v.box = mask_box(mask, int(cv.pinhole().width), int(cv.pinhole().height), margin);
  }
  return v;
}

// The view restricted to a box: the camera's principal point moves, the image is cut out.
SplatView crop(const ViewData& v) {
  if (v.box.empty()) return v.view;
  SplatView c = v.view;
  const int w = int(v.view.camera.width), bw = v.box.x1 - v.box.x0, bh = v.box.y1 - v.box.y0;
  c.camera.width = uint32_t(bw), c.camera.height = uint32_t(bh);
  c.camera.cx -= v.box.x0, c.camera.cy -= v.box.y0;
  c.image.resize(size_t(bw) * bh * 3);
  for (int y = 0; y < bh; ++y)
    std::copy_n(v.view.image.begin() + ((size_t(y + v.box.y0) * w + v.box.x0) * 3), size_t(bw) * 3,
                c.image.begin() + size_t(y) * bw * 3);
  return c;
}

// Median colour of the pixels outside the boxes (the dome's background).
std::array<float, 3> background_of(const std::vector<ViewData>& views) {
  std::array<std::vector<float>, 3> px;
  for (const auto& v : views) {
    const int w = int(v.view.camera.width), h = int(v.view.camera.height);
    for (int y = 0; y < h; y += 4)
      for (int x = 0; x < w; x += 4) {
        if (!v.box.empty() && x >= v.box.x0 && x < v.box.x1 && y >= v.box.y0 && y < v.box.y1) continue;
        for (int c = 0; c < 3; ++c) px[c].push_back(v.view.image[(size_t(y) * w + x) * 3 + c]);
      }
  }
  std::array<float, 3> bg{0, 0, 0};
  for (int c = 0; c < 3; ++c)
    if (!px[c].empty()) {
      std::nth_element(px[c].begin(), px[c].begin() + px[c].size() / 2, px[c].end());
      bg[c] = px[c][px[c].size() / 2];
    }
  return bg;
}

void add_training_options(Args& a) {
  a.option("iterations", "2000", "optimisation steps (one view each)")
      .option("per-face", "1", "GaussianRat: Gaussians per face at the start")
      .option("seed", "1", "seed of the initialisation, the view order and densification")
      .option("scale", "1", "image resolution as a fraction of the calibrated one (intrinsics scaled to match)")
      .option("crop-margin", "24", "train on each view's rat box (mask box grown by this many pixels); -1: whole frames")
      .option("checkpoint-every", "500", "write the checkpoint OUT.checkpoint every this many iterations (0: none; OUT itself is written when the run ends)")
      .option("densify-every", "100", "densification interval (0: none)")
      .option("opacity-reset-every", "0", "3DGS's opacity reset: every this many iterations while densifying, opacities down to 0.01 (0: never)")
      .option("sh-degree", "0", "colour: 0 view-independent RGB, 1 degree-1 spherical harmonics (view-dependent, 3DGS's)")
      .option("lr-colour", "0.01", "learning rate of the colours")
      .option("lr-sh1", "0.0018", "learning rate of the degree-1 SH coefficients (--sh-degree 1)")
      .option("lr-offset", "0.05", "GaussianRat: learning rate of the normal offsets (mm)")
      .option("lr-means", "0.05", "baseline: learning rate of the means (mm)");
}

SplatTrainOptions training_options(const Args& a) {
  SplatTrainOptions o;
  o.iterations = static_cast<int>(a.integer_in("iterations", 1, 100000000));
  o.seed = static_cast<std::uint64_t>(a.integer_in("seed", 0, 1L << 40));
  const long every = a.integer_in("densify-every", 0, 100000000);
  o.densify.enabled = every > 0;
  o.densify.every = every > 0 ? static_cast<int>(every) : 100;
  o.densify.from = std::min(200, o.iterations / 10);
  const long reset = a.integer_in("opacity-reset-every", 0, 100000000);
  o.densify.opacity_reset_every = static_cast<int>(reset);
  o.lr.colour = a.number_in("lr-colour", 0, 1e3);
  o.lr.sh1 = a.number_in("lr-sh1", 0, 1e3);
  o.lr.offset = a.number_in("lr-offset", 0, 1e3);
  o.lr.means = a.number_in("lr-means", 0, 1e3);
  return o;
}

int run_train(const std::vector<std::string>& argv) {
  Args a("splat train", "Train GaussianRat (Gaussians bound to the model's dense surface) on a session's colour images, "
                        "or with --baseline the one-scene 3DGS baseline on the range's first frame.");
  a.required_option("data", "dataset directory with images/, masks/ and calibration.toml")
      .required_option("model", "RatBodyFormer model (`ratbody train`)")
      .required_option("session", "the session")
      .required_option("frames", "frames A:B (inclusive) to train on")
      .option("train-cameras", "all", "cameras to train on: all, or names / indices, comma-separated")
      .required_option("out", "output file: the Gaussians (safetensors, with the optimiser state: --resume continues from it), written when the run ends; an earlier OUT is removed when a run starts")
      .flag("resume", "continue from OUT.checkpoint (a killed run's) if it exists, else from OUT (the same bytes as an uninterrupted run)")
      .flag("baseline", "train free Gaussians on the first frame of --frames (the one-scene baseline)");
  add_training_options(a);
  add_backend_options(a);
  if (!a.parse(argv)) return kExitOk;
  const std::string dir = a.required("data"), session = a.required("session"), out = a.required("out");
  const std::string model_path = a.required("model");
  const auto range = frame_range(a.required("frames"), "frames");
  const SplatTrainOptions o0 = training_options(a);
  const long sh_degree = a.integer_in("sh-degree", 0, 1);
  const double scale = a.number_in("scale", 0, 1, Ends::open_low);
  const int margin = static_cast<int>(a.integer_in("crop-margin", -1, 100000));
  const long checkpoint_every = a.integer_in("checkpoint-every", 0, 100000000);
  auto be = backend_from(a);
  data::Calibration cal = data::read_dataset(dir).calibration.value_or(data::Calibration{});
  if (cal.cameras.empty()) throw BadInput(dir + ": the dataset has no calibration.toml");
  const auto cams = camera_names(a.str("train-cameras"), cal, "train-cameras");
  const Loaded l = load_dataset(dir, cams, scale);
  auto m = model::load_checkpoint(model_path, *be);
  const auto& cm = m->canonical();
  auto frames = session_frames(l.dataset, session, range);
  const bool baseline = a.on("baseline");
  if (baseline) frames.resize(1);
  std::printf("splat train: %s frames %d..%d of %s, %zu cameras, predicting the surfaces\n", baseline ? "baseline on" : "GaussianRat on",
              frames.front().frame, frames.back().frame, session.c_str(), cams.size());
  const FrameSurfaces fs_ = frame_surfaces(*m, frames);
  if (fs_.frames.empty()) throw BadInput("--frames: no frame of the range has enough keypoints for a surface");
  std::vector<ViewData> views;
  for (size_t k = 0; k < fs_.frames.size(); ++k)
    for (const auto& cam : cams) views.push_back(load_view(l, session, cam, fs_.frames[k], int(k), margin < 0 ? 0 : margin));
  std::vector<SplatView> train_views;
  for (const auto& v : views) train_views.push_back(margin < 0 ? v.view : crop(v));
  SplatTrainOptions o = o0;
  o.render.background = background_of(views);
  std::printf("splat train: %zu views of %zu frames (%ux%u%s), background %.3f %.3f %.3f\n", train_views.size(),
              fs_.frames.size(), views.front().view.camera.width, views.front().view.camera.height,
              margin < 0 ? "" : ", cropped to the rat", o.render.background[0], o.render.background[1], o.render.background[2]);
  const Eigen::MatrixXi& F = cm.surface.F;
  const int nverts = cm.surface.num_vertices();
  // The run's checkpoints go beside OUT, and OUT is written once, at the end: a killed run leaves no OUT that looks
  // like a finished one (OUT.checkpoint is removed when the run ends).
  const std::string checkpoint = out + ".checkpoint";
  remove_stale_temporaries(out);  // a run killed inside a write left OUT.tmp-PID.safetensors or OUT.checkpoint.tmp-PID.checkpoint
  remove_stale_temporaries(checkpoint);
  const std::string from = !a.on("resume") ? "" : fs::exists(checkpoint) ? checkpoint : fs::exists(out) ? out : "";
  std::unique_ptr<SplatTrainer> t;
  if (!from.empty()) {
    t = std::make_unique<SplatTrainer>(SplatTrainer::resume(*be, from, F, o));
    if (t->bound() == baseline) throw BadInput(from + ": --resume on a file of the other kind (--baseline or not)");
    if (t->sh_degree() != sh_degree)
      throw BadInput(from + ": --resume on a file of SH degree " + std::to_string(t->sh_degree()) + ", --sh-degree is " +
                     std::to_string(sh_degree));
    std::printf("splat train: resumed %s at iteration %d\n", from.c_str(), t->iteration());
  } else {
    BindingInit init;
    init.per_face = static_cast<int>(a.integer_in("per-face", 1, 1000));
    init.seed = o.seed;
    init.sh_degree = static_cast<int>(sh_degree);
    const BoundGaussians g = init_binding(cm.surface.num_faces(), static_cast<int>(fs_.surfaces[0].pose.size()), init);
    if (baseline)
      t = std::make_unique<SplatTrainer>(*be, free_from_binding(fs_.surfaces[0].vertices, F, g, fs_.surfaces[0].pose), o);
    else
      t = std::make_unique<SplatTrainer>(*be, F, nverts, g, o);
  }
  if (from != out) fs::remove(out);  // an earlier run's OUT is not this run's result
  const auto t0 = std::chrono::steady_clock::now();
  double loss_sum = 0, psnr_sum = 0;
  int window = 0;
  while (t->iteration() < o.iterations) {
    const SplatStep s = t->step(fs_.surfaces, train_views);
    loss_sum += s.loss, psnr_sum += s.psnr, ++window;
    if (s.iteration % 50 == 0 || s.iteration == o.iterations) {
      const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const int bar = static_cast<int>(30.0 * s.iteration / o.iterations);
      std::printf("[%-30s] %5d/%d  loss %.4f  PSNR %.2f dB  %d Gaussians  %.0f s\n", std::string(bar, '#').c_str(),
                  s.iteration, o.iterations, loss_sum / window, psnr_sum / window, s.gaussians, secs);
      std::fflush(stdout);
      loss_sum = psnr_sum = 0, window = 0;
    }
    if (checkpoint_every > 0 && s.iteration % checkpoint_every == 0 && s.iteration < o.iterations) t->save(checkpoint);
  }
  t->save(out);
  fs::remove(checkpoint);  // killed between the two, a resumed run redoes the last iterations from it: the same bytes
  std::printf("splat train: wrote %s (%d Gaussians, %d iterations)\n", out.c_str(), t->size(), t->iteration());
  return kExitOk;
}

// truth | render | |error|×4, one row per method, cut to the box (the whole frame without one).
Image side_by_side(const std::vector<std::vector<float>>& renders, const std::vector<float>& truth, int w, int h, Box box) {
  if (box.empty()) box = {0, 0, w, h};
  const int bw = box.x1 - box.x0, bh = box.y1 - box.y0;
  Image pic;
  pic.width = 3 * bw, pic.height = bh * static_cast<int>(renders.size());
  pic.rgb.assign(size_t(pic.width) * pic.height * 3, 0.0f);
  for (size_t r = 0; r < renders.size(); ++r)
    for (int y = 0; y < bh; ++y)
      for (int x = 0; x < bw; ++x)
        for (int c = 0; c < 3; ++c) {
          const size_t src = (size_t(y + box.y0) * w + x + box.x0) * 3 + c;
          const size_t row = size_t(r * bh + y) * pic.width;
          pic.rgb[(row + x) * 3 + c] = truth[src];
          pic.rgb[(row + bw + x) * 3 + c] = renders[r][src];
          pic.rgb[(row + 2 * bw + x) * 3 + c] = std::min(1.0f, 4 * std::abs(renders[r][src] - truth[src]));
        }
  return pic;
}

int run_eval(const std::vector<std::string>& argv) {
  Args a("splat eval", "PSNR and SSIM of GaussianRat (and the one-scene baseline) on held-out views and frames, on the "
                       "whole frame and inside the rat's dilated mask box.");
  a.required_option("gaussians", "GaussianRat file (`ratbody splat train`)")
      .option("baseline", "", "one-scene baseline file (`ratbody splat train --baseline`), optional")
      .required_option("model", "RatBodyFormer model the Gaussians were trained with")
      .required_option("data", "dataset directory")
      .required_option("session", "the session")
      .required_option("frames", "held-out frames A:B")
      .option("cameras", "all", "held-out cameras: all, or names / indices, comma-separated")
      .option("scale", "1", "image resolution as a fraction of the calibrated one (as trained)")
      .option("margin", "24", "pixels the mask box is grown by")
      .option("pictures", "3", "truth | render | error pictures to write (the first views)")
      .required_option("out", "output folder (created): report.md, report.json, pictures")
      .alias("report", "out");
  add_backend_options(a);
  if (!a.parse(argv)) return kExitOk;
  const std::string dir = a.required("data"), session = a.required("session"), report = a.str("out");
  const std::string gpath = a.required("gaussians"), model_path = a.required("model");
  const auto range = frame_range(a.required("frames"), "frames");
  const int margin = static_cast<int>(a.integer_in("margin", 0, 100000));
  const double scale = a.number_in("scale", 0, 1, Ends::open_low);
  const long pictures_wanted = a.integer_in("pictures", 0, 100000);
  auto be = backend_from(a);
  std::vector<std::pair<std::string, SplatModel>> methods;
  methods.push_back({"GaussianRat", load_splat_model(gpath)});
  if (!methods[0].second.bound) throw BadInput("--gaussians " + gpath + ": a baseline file (pass it as --baseline)");
  if (a.given("baseline")) {
    methods.push_back({"one-scene 3DGS", load_splat_model(a.str("baseline"))});
    if (methods[1].second.bound) throw BadInput("--baseline " + a.str("baseline") + ": a GaussianRat file, not a baseline");
  }
  data::Calibration cal = data::read_dataset(dir).calibration.value_or(data::Calibration{});
  if (cal.cameras.empty()) throw BadInput(dir + ": the dataset has no calibration.toml");
  const auto cams = camera_names(a.str("cameras"), cal, "cameras");
  const Loaded l = load_dataset(dir, cams, scale);
  auto m = model::load_checkpoint(model_path, *be);
  const auto& F = m->canonical().surface.F;
  if (methods[0].second.mesh_faces != F.rows() || methods[0].second.mesh_hash != faces_hash(F))
    throw BadInput("--gaussians " + gpath + ": trained on another surface than --model " + model_path + "'s");
  const auto frames = session_frames(l.dataset, session, range);
  const FrameSurfaces fs_ = frame_surfaces(*m, frames);
  nlohmann::json j;
  j["gaussians"] = gpath, j["data"] = dir, j["session"] = session;
  j["frames"] = {range.first, range.second};
  j["cameras"] = cams;
  j["margin_px"] = margin;
  struct Sum {
    double psnr = 0, ssim = 0, psnr_box = 0, ssim_box = 0;
    int n = 0;
  };
  std::vector<Sum> total(methods.size());
  std::vector<std::map<std::string, Sum>> per_cam(methods.size());
  std::vector<std::map<int, Sum>> per_frame(methods.size());
  // The pictures wait in memory until every view has been read and rendered: a bad view (a missing image, one of the
  // wrong size) stops eval before anything is written under --report.
  std::vector<std::pair<std::string, Image>> pictures;
  const size_t max_pictures = static_cast<size_t>(pictures_wanted);
  for (size_t k = 0; k < fs_.frames.size(); ++k)
    for (const auto& cam : cams) {
      const ViewData v = load_view(l, session, cam, fs_.frames[k], int(k), margin);
      const int w = int(v.view.camera.width), h = int(v.view.camera.height);
      std::vector<std::vector<float>> renders;
      nlohmann::json row = {{"frame", fs_.frames[k]}, {"camera", cam}};
      for (size_t mi = 0; mi < methods.size(); ++mi) {
        const SplatModel& sm = methods[mi].second;
        RenderOptions ro;
        ro.background = sm.background;
        const auto img = render_image(*be, v.view.camera, sm.world(F, fs_.surfaces[k]), ro);
        const double p = psnr(img, v.view.image, w, h), s = ssim(*be, img, v.view.image, w, h);
        const double pb = psnr(img, v.view.image, w, h, v.box), sb = ssim(*be, img, v.view.image, w, h, v.box);
        for (Sum* S : {&total[mi], &per_cam[mi][cam], &per_frame[mi][fs_.frames[k]]}) S->psnr += p, S->ssim += s, S->psnr_box += pb, S->ssim_box += sb, ++S->n;
        row[methods[mi].first] = {{"psnr", p}, {"ssim", s}, {"psnr_box", pb}, {"ssim_box", sb}};
        renders.push_back(img);
      }
      j["views"].push_back(row);
      if (pictures.size() < max_pictures)
        pictures.push_back({(fs::path(report) / ("heldout_" + cam + "_" + std::to_string(fs_.frames[k]) + ".png")).string(),
                            side_by_side(renders, v.view.image, w, h, v.box)});
    }
  std::ostringstream md;
  md << "# GaussianRat held-out views\n\n" << gpath << " on " << dir << ", session " << session << ", frames " << range.first
     << ":" << range.second << " (" << fs_.frames.size() << " with surfaces), cameras " << cams.size()
     << ". PSNR in dB, SSIM (11×11 Gaussian window); *box*: inside the rat's mask box grown by " << margin << " px.\n\n";
  md << "| method | PSNR | SSIM | PSNR box | SSIM box | views |\n|---|---|---|---|---|---|\n";
  char buf[256];
  for (size_t mi = 0; mi < methods.size(); ++mi) {
    const Sum& S = total[mi];
    std::snprintf(buf, sizeof buf, "| %s | %.2f | %.3f | %.2f | %.3f | %d |\n", methods[mi].first.c_str(), S.psnr / S.n,
                  S.ssim / S.n, S.psnr_box / S.n, S.ssim_box / S.n, S.n);
    md << buf;
    j["summary"][methods[mi].first] = {{"psnr", S.psnr / S.n}, {"ssim", S.ssim / S.n}, {"psnr_box", S.psnr_box / S.n},
                                       {"ssim_box", S.ssim_box / S.n}, {"views", S.n}};
  }
  md << "\nPer camera (PSNR box / SSIM box):\n\n| camera |";
  for (const auto& me : methods) md << " " << me.first << " |";
  md << "\n|---|";
  for (size_t mi = 0; mi < methods.size(); ++mi) md << "---|";
  md << "\n";
  for (const auto& cam : cams) {
    md << "| " << cam << " |";
    for (size_t mi = 0; mi < methods.size(); ++mi) {
      const Sum& S = per_cam[mi][cam];
      std::snprintf(buf, sizeof buf, " %.2f / %.3f |", S.psnr_box / S.n, S.ssim_box / S.n);
      md << buf;
    }
    md << "\n";
  }
  md << "\nPer frame (PSNR box / SSIM box):\n\n| frame |";
  for (const auto& me : methods) md << " " << me.first << " |";
  md << "\n|---|";
  for (size_t mi = 0; mi < methods.size(); ++mi) md << "---|";
  md << "\n";
  for (int f : fs_.frames) {
    md << "| " << f << " |";
    for (size_t mi = 0; mi < methods.size(); ++mi) {
      const Sum& S = per_frame[mi][f];
      std::snprintf(buf, sizeof buf, " %.2f / %.3f |", S.psnr_box / S.n, S.ssim_box / S.n);
      md << buf;
    }
    md << "\n";
  }
  auto write_atomic = [](const fs::path& p, const std::string& text) {
    write_file_atomically(p.string(), [&](std::ostream& o) { o << text; });
  };
  fs::create_directories(report);
  for (const auto& [path, pic] : pictures) write_png(path, pic);
  write_atomic(fs::path(report) / "report.json", j.dump(2) + "\n");
  write_atomic(fs::path(report) / "report.md", md.str());
  std::fputs(md.str().c_str(), stdout);
  std::printf("splat eval: wrote %s/report.md, report.json and %d pictures\n", report.c_str(), int(pictures.size()));
  return kExitOk;
}

int run_export(const std::vector<std::string>& argv) {
  Args a("splat export", "Write one frame's Gaussians in world space as a standard 3DGS .ply (for splat viewers).");
  a.required_option("gaussians", "Gaussians file (`ratbody splat train`)")
      .option("model", "", "RatBodyFormer model (required for GaussianRat files)")
      .option("data", "", "dataset directory (required for GaussianRat files: the frame's keypoints)")
      .option("session", "", "the session (required for GaussianRat files)")
      .option("frame", "", "the frame (required for GaussianRat files)")
      .required_option("out", "output file: the .ply to write");
  add_backend_options(a);
  if (!a.parse(argv)) return kExitOk;
  backend_name(a);
  const std::string gpath = a.str("gaussians"), out = a.str("out");
  const SplatModel sm = load_splat_model(gpath);
  if (!sm.bound) {
    write_gaussians_ply(out, ply_gaussians(free_world(sm.free)));
  } else {
    auto be = backend_from(a);
    auto m = model::load_checkpoint(a.required("model"), *be);
    const auto& F = m->canonical().surface.F;
    if (sm.mesh_faces != F.rows() || sm.mesh_hash != faces_hash(F))
      throw BadInput("--gaussians " + gpath + ": trained on another surface than --model's");
    const auto range = frame_range(a.required("frame"), "frame");
    const auto frames = session_frames(data::read_dataset(a.required("data")), a.required("session"), {range.first, range.first});
    const FrameSurfaces fs_ = frame_surfaces(*m, frames);
    if (fs_.frames.empty()) throw BadInput("--frame: too few keypoints for a surface");
    write_gaussians_ply(out, ply_gaussians(fs_.surfaces[0].vertices, F, sm.gaussians, fs_.surfaces[0].pose));
  }
  std::printf("splat export: wrote %s (%d Gaussians)\n", out.c_str(), sm.bound ? sm.gaussians.size() : sm.free.size());
  return kExitOk;
}

int run(const std::vector<std::string>& argv) {
  if (argv.empty() || argv[0] == "--help" || argv[0] == "-h") {
    std::printf("usage: ratbody splat train|eval|export [options]   (ratbody splat SUBCOMMAND --help)\n");
    return argv.empty() ? kExitBadInput : kExitOk;
  }
  const std::vector<std::string> rest(argv.begin() + 1, argv.end());
  if (argv[0] == "train") return run_train(rest);
  if (argv[0] == "eval") return run_eval(rest);
  if (argv[0] == "export") return run_export(rest);
  throw BadInput("splat: unknown subcommand '" + argv[0] + "' (train, eval, export)");
}

const CommandRegistration registration("splat", {"GaussianRat: train, evaluate, export Gaussians bound to the surface", run});

}  // namespace
}  // namespace ratbody::cli

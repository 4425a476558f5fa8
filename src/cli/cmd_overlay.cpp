// ratbody overlay: the predicted dense surface (shaded by its normal, semi-transparent, z-buffered so that the far
// side does not show through) and the keypoints drawn over each camera's own video, through the calibration with
// its lens distortion: one MP4 per camera and PNG stills. From predict's output folder (--surfaces), or predicting
// first from a keypoint file (--keypoints, with --model or the shipped model).
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <set>

#include "cli/args.hpp"
#include "cli/backend_choice.hpp"
#include "cli/command.hpp"
#include "cli/model_options.hpp"
#include "cli/predict_inputs.hpp"
#include "cli/predict_options.hpp"
#include "cli/predict_outputs.hpp"
#include "cli/predict_session.hpp"
#include "cli/progress.hpp"
#include "cli/surfaces_folder.hpp"
#include "ratbody/data/calibration.hpp"
#include "ratbody/geom/camera_projection.hpp"
#include "ratbody/geom/overlay_raster.hpp"
#include "ratbody/model/checkpoint.hpp"
#include "ratbody/model/dense_surface.hpp"
#include "ratbody/model/shipped_model.hpp"
#include "ratbody/splat/camera.hpp"
#include "ratbody/splat/video.hpp"
#include "ratbody/splat/video_reader.hpp"

namespace ratbody::cli {
namespace {
namespace fs = std::filesystem;
using Colour = std::array<float, 3>;

constexpr Colour kSurfaceColour = {1.0f, 0.55f, 0.1f};  // orange: far from the colours of rats and floors
constexpr const char* kStage = ".overlay.partial";

// Keypoint colours: left side green, right side magenta, nose yellow, the rest (tail base) cyan.
Colour keypoint_colour(const std::string& name) {
  auto ends = [&](const std::string& s) { return name.size() >= s.size() && name.compare(name.size() - s.size(), s.size(), s) == 0; };
  if (ends("_left")) return {0, 1, 0};
  if (ends("_right")) return {1, 0, 1};
  if (name == "nose") return {1, 1, 0};
  return {0, 1, 1};
}

geom::DistortedPinhole camera_of(const data::CameraCalibration& c) {
  geom::DistortedPinhole p;
  p.width = c.width, p.height = c.height;
  p.fx = c.matrix[0][0], p.skew = c.matrix[0][1], p.cx = c.matrix[0][2], p.fy = c.matrix[1][1], p.cy = c.matrix[1][2];
  p.distortion = c.distortions;
  const Eigen::Vector3d r(c.rotation[0], c.rotation[1], c.rotation[2]);
  p.R = r.norm() > 0 ? Eigen::AngleAxisd(r.norm(), r.normalized()).toRotationMatrix() : Eigen::Matrix3d::Identity();
  p.t = Eigen::Vector3d(c.translation[0], c.translation[1], c.translation[2]);
  return p;
}

// The surface over the frame: the nearest face's colour, darker where it turns away, blended with `opacity`.
void blend_surface(splat::Image& im, const geom::SurfaceLayer& L, double opacity) {
  for (size_t k = 0; k < L.face.size(); ++k) {
    if (L.face[k] < 0) continue;
    const float shade = 0.35f + 0.65f * L.facing[k];
    for (int c = 0; c < 3; ++c) {
      float& v = im.rgb[3 * k + c];
      v = float((1 - opacity) * v + opacity * shade * kSurfaceColour[c]);
    }
  }
}

// A filled disc of radius r (pixels) in the keypoint's colour, ringed in black, on top of everything.
void draw_disc(splat::Image& im, double u, double v, int r, const Colour& colour) {
  if (!std::isfinite(u) || !std::isfinite(v)) return;
  const int x0 = int(std::floor(u)) - r - 2, y0 = int(std::floor(v)) - r - 2;
  for (int y = y0; y <= y0 + 2 * r + 4; ++y)
    for (int x = x0; x <= x0 + 2 * r + 4; ++x) {
      if (x < 0 || y < 0 || x >= im.width || y >= im.height) continue;
      const double d = std::hypot(x - u, y - v);
      if (d > r + 1.0) continue;
      float* px = &im.rgb[(size_t(y) * im.width + x) * 3];
      for (int c = 0; c < 3; ++c) px[c] = d <= r ? colour[c] : 0.0f;
    }
}

struct CameraVideo {
  std::string name, path;
  geom::DistortedPinhole camera;
  std::unique_ptr<splat::VideoReader> reader;
  std::unique_ptr<splat::VideoFile> writer;
};

// --video CAM=FILE may be given once per camera; the option parser keeps one value per option, so they are taken
// out of the arguments first.
std::vector<std::string> take_videos(std::vector<std::string>& argv) {
  std::vector<std::string> videos, rest;
  for (size_t i = 0; i < argv.size(); ++i) {
    if (argv[i] == "--video") {
      if (i + 1 >= argv.size()) throw BadInput("overlay: --video needs a value (CAM=FILE)");
      videos.push_back(argv[++i]);
    } else if (argv[i].rfind("--video=", 0) == 0) {
      videos.push_back(argv[i].substr(8));
    } else {
      rest.push_back(argv[i]);
    }
  }
  argv = rest;
  return videos;
}

// The staging folder inside --out: removed unless every output was written and moved into place.
struct Stage {
  fs::path dir;
  bool committed = false;
  explicit Stage(const fs::path& out) : dir(out / kStage) {
    fs::remove_all(dir);  // what a killed run left
    fs::create_directories(dir);
  }
  ~Stage() {
    std::error_code ec;
    if (!committed) fs::remove_all(dir, ec);
  }
  void commit(const fs::path& out) {
    for (const auto& e : fs::directory_iterator(dir)) {
      const fs::path target = out / e.path().filename();
      fs::remove_all(target);
      fs::rename(e.path(), target);
    }
    fs::remove_all(dir);
    committed = true;
  }
};

int run(const std::vector<std::string>& args) {
  std::vector<std::string> argv = args;
  const std::vector<std::string> video_specs = take_videos(argv);
  Args a("overlay",
         "Draw the predicted surface (shaded, semi-transparent) and the keypoints over each camera's own video, through the "
         "calibration with its lens distortion: OUT/CAM.mp4 per camera, OUT/CAM_FRAME.png stills. Video frame n is the keypoint "
         "file's frame n (a file that numbers a sample of the video's frames, as DANNCE's sampleID does: only those are drawn).");
  a.option("surfaces", "", "(this or --keypoints required) a folder of `ratbody predict --meshes`")
      .option("keypoints", "", "(this or --surfaces required) keypoint file: predicted first (into OUT/surfaces) without --surfaces; with it, the keypoints drawn "
                               "(default: the file surface.json names)");
  add_model_option(a);
  // As predict reads and predicts the file (the calibration is in the keypoint file's units); --frames are video frames too.
  add_keypoint_reading_options(a);
  add_prediction_options(a);
  a.required_option("calibration", "Anipose calibration.toml of the cameras (its distortion is applied)")
      .option("video", "", "(required, once per camera) CAM=FILE: camera CAM's video (its name in the calibration), or a folder of its frames "
                          "as images (.png/.jpg, in name order); the MP4 written keeps the video's frame rate (30 for a folder)")
      .option("stills", "3", "PNG stills per camera, evenly spread over the frames with a surface (0: none)")
      .option("opacity", "0.55", "of the surface over the video, 0..1")
      .required_option("out", "output folder (created): CAM.mp4, CAM_FRAME.png (and surfaces/ when predicted here)")
      .flag("overwrite", "replace what an earlier overlay wrote in --out (without it a folder that holds files is refused)");
  add_backend_options(a);
  if (!a.parse(argv)) return kExitOk;

  // Everything that can be checked is, before any work and before --out is touched.
  const std::string out = a.str("out"), cal_path = a.str("calibration");
  const bool from_surfaces = a.given("surfaces");
  if (!from_surfaces && !a.given("keypoints")) throw BadInput("overlay: give --surfaces DIR (predict's output) or --keypoints FILE");
  if (from_surfaces && a.given("model")) throw BadInput("overlay: --model predicts from --keypoints; not with --surfaces");
  if (video_specs.empty()) throw BadInput("overlay: --video CAM=FILE is required (once per camera)");
  backend_name(a);
  const ModelChoice models = model_choice(a);
  PredictSettings st = predict_settings_from(a, models, true);
  const long stills = a.integer_in("stills", 0, 100000);
  const double opacity = a.number_in("opacity", 0, 1);
  const std::optional<FrameRange> range = st.frames;
  const data::Calibration cal = data::read_calibration(cal_path);

  std::optional<SurfacesFolder> folder;
  if (from_surfaces) folder = read_surfaces_folder(a.str("surfaces"));
  io::KeypointTrack kp;
  if (a.given("keypoints")) {
    const std::string kp_path = a.str("keypoints");
    std::error_code ec;
    if (!fs::exists(kp_path, ec)) throw BadInput("--keypoints " + kp_path + ": no such file");
    kp = io::read_keypoints(kp_path, st.format, st.map, st.read);
  } else {
    kp = recorded_keypoints(*folder);
  }
  const long file_frames = folder ? folder->frames_in_file : long(kp.num_frames());
  if (folder && long(kp.num_frames()) != folder->frames_in_file)
    throw BadInput("--keypoints " + kp.source_path + ": has " + std::to_string(kp.num_frames()) + " frames, the surfaces' keypoint file had " +
                   std::to_string(folder->frames_in_file));
  // Video frame n is the file's frame number n. A file numbering its frames 0..F-1 (Anipose, SLEAP) goes with a
  // video of exactly F frames; one that numbers a sample of the video's frames (DANNCE's sampleID) with a video
  // longer than its highest number, of which only the numbered frames are drawn and written.
  if (kp.frames.empty()) throw BadInput(kp.source_path + ": has no frames");
  const auto [lowest, highest] = std::minmax_element(kp.frames.begin(), kp.frames.end());
  if (*lowest < 0) throw BadInput(kp.source_path + ": frame number " + std::to_string(*lowest) + " is not a video frame (negative)");
  const bool dense = *highest == file_frames - 1 && long(std::set<int>(kp.frames.begin(), kp.frames.end()).size()) == file_frames;
  const long highest_frame = *highest;
  const std::string up_read = folder ? folder->up_read : kp.source_up, units_read = folder ? folder->units_read : kp.source_units;

  // The video frames drawn: [first, end), all of them, or (a sampling file) the numbered ones in it. With
  // --frames, the videos need to hold only those (first_asked to last_asked), not the whole file's.
  long first = 0, end = highest_frame + 1;
  if (range) {
    first = std::max(first, range->first.value_or(0));
    end = std::min(end, range->end.value_or(end));
  }
  size_t to_write = 0;
  long first_asked = end, last_asked = -1;
  for (long n = first; n < end && dense; ++n) ++to_write, first_asked = std::min(first_asked, n), last_asked = n;
  for (int f : kp.frames)
    if (!dense && f >= first && f < end) ++to_write, first_asked = std::min(first_asked, long(f)), last_asked = std::max(last_asked, long(f));
  if (to_write == 0)
    throw BadInput("overlay: --frames " + (range ? range->text() : std::string()) + " holds none of the keypoint file's frames (numbered " + std::to_string(*lowest) +
                   " to " + std::to_string(highest_frame) + ")");
  end = last_asked + 1;  // no video frame after the last one drawn is read

  std::vector<CameraVideo> cams;
  for (const std::string& spec : video_specs) {
    const auto eq = spec.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == spec.size())
      throw BadInput("overlay: --video '" + spec + "': expected CAM=FILE (the camera's name in " + cal_path + ")");
    CameraVideo cv;
    cv.name = spec.substr(0, eq), cv.path = spec.substr(eq + 1);
    for (const auto& other : cams)
      if (other.name == cv.name) throw BadInput("overlay: --video " + cv.name + " is given twice");
    const data::CameraCalibration& cc = splat::find_camera(cal, cv.name, cal_path);
    cv.camera = camera_of(cc);
    cv.reader = std::make_unique<splat::VideoReader>(cv.path);
    if (cv.reader->width() != cc.width || cv.reader->height() != cc.height)
      throw BadInput("--video " + cv.name + "=" + cv.path + ": is " + std::to_string(cv.reader->width()) + "x" +
                     std::to_string(cv.reader->height()) + ", camera " + cv.name + " of " + cal_path + " is " + std::to_string(cc.width) +
                     "x" + std::to_string(cc.height));
    if (range && cv.reader->frames() <= last_asked)  // a part of the file: only its frames must be in the video
      throw BadInput("--video " + cv.name + "=" + cv.path + ": has " + std::to_string(cv.reader->frames()) + " frames, --frames " +
                     range->text() + " asks for frames " + std::to_string(first_asked) + " to " + std::to_string(last_asked) +
                     " (video frame n is the file's frame n)");
    if (!range && dense && cv.reader->frames() != file_frames)
      throw BadInput("--video " + cv.name + "=" + cv.path + ": has " + std::to_string(cv.reader->frames()) + " frames, the keypoint file " +
                     std::to_string(file_frames) + " (video frame n is the file's frame n)");
    if (!range && !dense && cv.reader->frames() <= highest_frame)
      throw BadInput("--video " + cv.name + "=" + cv.path + ": has " + std::to_string(cv.reader->frames()) +
                     " frames, the keypoint file numbers frames up to " + std::to_string(highest_frame) +
                     " (video frame n is the file's frame n)");
    cams.push_back(std::move(cv));
  }

  const OutputRoot root(out);
  std::error_code ec;
  if (!a.on("overwrite"))
    for (const auto& e : fs::directory_iterator(root.path(), ec))
      if (e.path().filename() != kStage)
        throw BadInput("--out " + out + ": already holds files (" + e.path().filename().string() +
                       "): pass --overwrite to replace what overlay writes, or choose another --out");
  Stage stage(root.path());

  if (!from_surfaces) {
    // Predict first, as `ratbody predict --meshes` does, into OUT/surfaces.
    check_model_files(models);
    auto be = backend_from(a);
    const auto members = load_models(models, *be, "overlay");
    std::vector<model::RatBodyFormer*> run_models;
    for (const auto& m : members) run_models.push_back(m.get());
    check_map_gives_model_keypoints(run_models.front()->canonical(), st);
    const fs::path dir = stage.dir / "surfaces";
    fs::create_directories(dir);
    predict_session(run_models, st, SessionInput{a.str("keypoints"), fs::path(a.str("keypoints")).stem().string()}, dir);
    folder = read_surfaces_folder(dir.string(), "predicted surfaces");
  }

  // Stills: evenly spread over the frames of the range that have a surface.
  std::vector<int> with_surface;
  for (const auto& [f, p] : folder->meshes)
    if (f >= first && f < end) with_surface.push_back(f);
  if (with_surface.empty()) throw BadInput("overlay: no frame from " + std::to_string(first) + " to " + std::to_string(end - 1) + " has a surface");
  std::vector<int> still_frames;
  for (long i = 0; i < stills && !with_surface.empty(); ++i) {
    const size_t at = stills == 1 ? with_surface.size() / 2 : size_t(std::lround(double(i) * double(with_surface.size() - 1) / double(stills - 1)));
    if (still_frames.empty() || still_frames.back() != with_surface[at]) still_frames.push_back(with_surface[at]);
  }
  std::map<int, size_t> kp_row;
  for (size_t f = 0; f < kp.num_frames(); ++f) kp_row[kp.frames[f]] = f;

  for (auto& c : cams) {
    const double fps = c.reader->fps() > 0 ? c.reader->fps() : 30.0;
    c.writer = std::make_unique<splat::VideoFile>((stage.dir / (c.name + ".mp4")).string(), c.reader->width(), c.reader->height(), fps);
  }
  const int radius = std::max(2, std::min(cams[0].camera.width, cams[0].camera.height) / 80);
  Progress progress("overlay", to_write);
  size_t drawn = 0, pngs = 0;
  for (long n = 0; n < end; ++n) {
    if (n < first || (!dense && !kp_row.count(int(n)))) {
      for (auto& c : cams) c.reader->skip();
      continue;
    }
    const auto mesh = folder->meshes.find(int(n));
    Eigen::MatrixXd V;
    if (mesh != folder->meshes.end()) V = to_file_frame(folder->vertices(int(n)), up_read, units_read);
    Eigen::MatrixXd K;  // this frame's observed keypoints, in the file's frame (NaN rows where not observed)
    std::vector<Colour> colours;
    if (const auto row = kp_row.find(int(n)); row != kp_row.end()) {
      K.setConstant(long(kp.num_keypoints()), 3, std::nan(""));
      for (size_t k = 0; k < kp.num_keypoints(); ++k) {
        colours.push_back(keypoint_colour(kp.keypoint_names[k]));
        if (kp.is_observed(row->second, k))
          for (int i = 0; i < 3; ++i) K(long(k), i) = kp.point(row->second, k)[i];
      }
      K = to_file_frame(K, up_read, units_read);
    }
    for (auto& c : cams) {
      splat::Image im = c.reader->next();
      if (V.rows() > 0) {
        blend_surface(im, geom::rasterize_projected(geom::project_points(c.camera, V), folder->faces, im.width, im.height), opacity);
        ++drawn;
      }
      if (K.rows() > 0) {
        const geom::Projection kpx = geom::project_points(c.camera, K);
        for (Eigen::Index k = 0; k < K.rows(); ++k)
          if (kpx.usable[size_t(k)]) draw_disc(im, kpx.pixels(k, 0), kpx.pixels(k, 1), radius, colours[size_t(k)]);
      }
      c.writer->add(im);
      if (std::find(still_frames.begin(), still_frames.end(), int(n)) != still_frames.end()) {
        char name[32];
        std::snprintf(name, sizeof name, "_%06ld.png", n);
        splat::write_png((stage.dir / (c.name + name)).string(), im);
        ++pngs;
      }
    }
    progress.advance(1);
  }
  progress.finish();
  for (auto& c : cams) c.writer->commit();
  stage.commit(root.path());
  std::printf("overlay: %zu frames of %zu camera%s (%zu views with a surface), wrote %zu MP4%s and %zu stills in %s\n", to_write,
              cams.size(), cams.size() == 1 ? "" : "s", drawn, cams.size(), cams.size() == 1 ? "" : "s", pngs, out.c_str());
  return kExitOk;
}

const CommandRegistration registration("overlay", {"draw predicted surfaces and keypoints over the lab's own videos (MP4, PNG)", run});

}  // namespace
}  // namespace ratbody::cli

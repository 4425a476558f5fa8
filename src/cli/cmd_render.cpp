// ratbody render: offscreen renders of GaussianRat driven by a keypoint file — each frame's surface from
// RatBodyFormer, the Gaussians bound to it, rendered through calibrated cameras or an orbit of new views (PNG).
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <memory>

#include "cli/args.hpp"
#include "cli/backend_choice.hpp"
#include "cli/command.hpp"
#include "ratbody/data/calibration.hpp"
#include "ratbody/io/keypoints.hpp"
#include "ratbody/model/checkpoint.hpp"
#include "ratbody/splat/camera.hpp"
#include "ratbody/splat/surfaces.hpp"
#include "ratbody/splat/train.hpp"
#include "ratbody/splat/video.hpp"

namespace ratbody::cli {
namespace {
namespace fs = std::filesystem;
using namespace ratbody::splat;

std::string padded(int frame) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "%06d", frame);
  return buf;
}

// A camera at `eye` looking at `at` with +z up (OpenCV axes), intrinsics of `like`.
PinholeCamera look_at(const PinholeCamera& like, const Eigen::Vector3d& eye, const Eigen::Vector3d& at) {
  const Eigen::Vector3d z = (at - eye).normalized();
  Eigen::Vector3d x = z.cross(Eigen::Vector3d(0, 0, 1));
  if (x.norm() < 1e-9) x = Eigen::Vector3d(1, 0, 0);
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);
  PinholeCamera c = like;
  for (int j = 0; j < 3; ++j) c.R[j] = x[j], c.R[3 + j] = y[j], c.R[6 + j] = z[j];
  for (int i = 0; i < 3; ++i) c.t[i] = -(c.R[3 * i] * eye[0] + c.R[3 * i + 1] * eye[1] + c.R[3 * i + 2] * eye[2]);
  return c;
}

PinholeCamera resized(PinholeCamera c, int w, int h) {
  if (w <= 0 || h <= 0) return c;
  const double sx = double(w) / c.width, sy = double(h) / c.height;
  c.fx *= sx, c.fy *= sy;
  c.cx = (c.cx + 0.5) * sx - 0.5, c.cy = (c.cy + 0.5) * sy - 0.5;
  c.width = uint32_t(w), c.height = uint32_t(h);
  return c;
}

// The camera cut to the box (grown by `margin` pixels, inside the image) around the projections of every vertex
// in front of it of every surface: one box for the whole sequence, so a strip or video keeps the rat's motion.
// The principal point moves with the box; pixels keep their place on the sensor. Unchanged when no vertex is seen.
PinholeCamera cropped_to(const PinholeCamera& c, const std::vector<SplatFrame>& surfaces, long margin) {
  double u0 = INFINITY, v0 = INFINITY, u1 = -INFINITY, v1 = -INFINITY;
  for (const SplatFrame& s : surfaces)
    for (Eigen::Index i = 0; i < s.vertices.rows(); ++i) {
      double x[3];
      for (int r = 0; r < 3; ++r)
        x[r] = c.R[3 * r] * s.vertices(i, 0) + c.R[3 * r + 1] * s.vertices(i, 1) + c.R[3 * r + 2] * s.vertices(i, 2) + c.t[r];
      if (x[2] < c.near) continue;
      const double u = c.fx * x[0] / x[2] + c.cx, v = c.fy * x[1] / x[2] + c.cy;
      u0 = std::min(u0, u), u1 = std::max(u1, u), v0 = std::min(v0, v), v1 = std::max(v1, v);
    }
  const double W = c.width, H = c.height;
  double x0 = std::clamp(std::floor(u0) - margin, 0.0, W), x1 = std::clamp(std::ceil(u1) + 1 + margin, 0.0, W);
  double y0 = std::clamp(std::floor(v0) - margin, 0.0, H), y1 = std::clamp(std::ceil(v1) + 1 + margin, 0.0, H);
  if (!(x1 > x0 && y1 > y0)) return c;
  // Even sizes (video encoders want them) where the image has room.
  auto even = [](double& lo, double& hi, double limit) {
    if (int(hi - lo) % 2 == 0) return;
    if (hi < limit)
      ++hi;
    else if (lo > 0)
      --lo;
  };
  even(x0, x1, W), even(y0, y1, H);
  PinholeCamera out = c;
  out.cx -= x0, out.cy -= y0;
  out.width = uint32_t(x1 - x0), out.height = uint32_t(y1 - y0);
  return out;
}

// STEM.png, and with exr STEM.exr (RGBA) and STEM_depth.exr.
Image write_view(Backend& be, const PinholeCamera& c, const WorldGaussians& w, const RenderOptions& ro,
                 const std::string& stem, bool exr) {
  const RenderedView v = render_view(be, c, w, ro, exr);
  const Image im{int(c.width), int(c.height), v.rgb};
  write_png(stem + ".png", im);
  if (exr) {
    write_exr_rgba(stem + ".exr", im, v.alpha);
    write_exr_map(stem + "_depth.exr", im.width, im.height, v.depth);
  }
  return im;
}

int run(const std::vector<std::string>& argv) {
  Args a("render", "Render GaussianRat offscreen from a keypoint file: PNG per frame and camera, or an orbit of new views.");
  a.required_option("gaussians", "GaussianRat file (`ratbody splat train`)")
      .required_option("model", "RatBodyFormer model the Gaussians were trained with")
      .required_option("keypoints", "keypoint file (as `ratbody predict` reads it)")
      .option("format", "auto", "auto | ratbody | anipose | dannce | sleap | dlc")
      .option("map", "", "keypoint map (JSON, assets/maps/)")
      .option("session", "", "ratbody dataset: which session")
      .option("individual", "", "the rat: a ratbody dataset's individual, or a name for this rat")
      .required_option("calibration", "Anipose calibration.toml (pinhole with its matrix; distortion is not applied)")
      .option("camera", "all", "camera name, or all")
      .option("width", "0", "image width (0: the calibration's)")
      .option("height", "0", "image height (0: the calibration's)")
      .option("frames", "", "only these frames of the file: A:B (inclusive)")
      .option("every", "1", "only every N-th of those frames (the first, the N+1-th, ...): a strip of a longer motion")
      .flag("strip", "also write the frames side by side: CAMERA/strip.png, or with --orbit orbit/sequence_VIEW.png")
      .flag("exr", "also write FRAME.exr (RGBA float) and FRAME_depth.exr (expected depth, mm) beside each PNG")
      .option("video", "", "also write the frames of the one --camera as an MP4 (OpenCV VideoWriter, mp4v) at this path")
      .option("fps", "30", "frames per second of --video")
      .option("orbit", "0", "instead of the cameras: this many views on a circle framing the first frame's rat")
      .option("crop-margin", "", "cut each camera's frames to the box around the rat's surface over all the frames, grown by this many pixels (not with --orbit)")
      .required_option("out", "output folder (created): CAMERA/FRAME.png (or orbit/FRAME_VIEW.png and orbit/FRAME_strip.png, the views side by side)");
  add_backend_options(a);
  if (!a.parse(argv)) return kExitOk;
  backend_name(a);
  const std::string gpath = a.str("gaussians"), out = a.str("out"), cal_path = a.str("calibration");
  const long W = a.integer_in("width", 0, 16384), H = a.integer_in("height", 0, 16384), orbit = a.integer_in("orbit", 0, 100000);
  if ((W == 0) != (H == 0)) throw BadInput("--width and --height: both positive, or both 0");
  const long every = a.integer_in("every", 1, 1000000);
  const bool crop = a.given("crop-margin");
  const long crop_margin = crop ? a.integer_in("crop-margin", 0, 100000) : 0;
  if (crop && orbit > 0) throw BadInput("--crop-margin: not with --orbit (its views frame the rat already)");
  const SplatModel sm = load_splat_model(gpath);
  const data::Calibration cal = data::read_calibration(cal_path);
  std::vector<PinholeCamera> cams;
  std::vector<std::string> names;
  if (a.str("camera") == "all") {
    for (const auto& c : cal.cameras) cams.push_back(resized(pinhole_of(c), int(W), int(H))), names.push_back(c.name);
  } else {
    cams.push_back(resized(pinhole_of(find_camera(cal, a.str("camera"), cal_path)), int(W), int(H)));
    names.push_back(a.str("camera"));
  }
  if (cams.empty()) throw BadInput(cal_path + ": no cameras");
  const std::string video_path = a.str("video");
  const double fps = a.number_in("fps", 0, 1000, Ends::open_low);
  if (!video_path.empty() && (orbit > 0 || cams.size() != 1))
    throw BadInput("--video: give one --camera (not all, not with --orbit); the video is that camera's frames");
  auto be = backend_from(a);
  auto m = model::load_checkpoint(a.str("model"), *be);
  auto& cm = m->canonical();
  const auto& F = cm.surface.F;
  if (sm.bound && (sm.mesh_faces != F.rows() || sm.mesh_hash != faces_hash(F)))
    throw BadInput("--gaussians " + gpath + ": trained on another surface than --model's");
  io::KeypointReadOptions ko;
  ko.session = a.str("session");
  ko.individual = a.str("individual");
  std::optional<io::KeypointMap> map;
  if (a.given("map")) map = io::read_keypoint_map(a.str("map"));
  const std::string kp_path = a.str("keypoints");
  const io::KeypointTrack kp = io::read_keypoints(kp_path, io::parse_keypoint_format(a.str("format")), map, ko);
  if (kp.keypoint_names != cm.keypoint_names) throw BadInput(kp_path + ": keypoints differ from the model's");
  std::vector<model::Frame> frames;
  int first = std::numeric_limits<int>::min(), last = std::numeric_limits<int>::max();
  if (a.given("frames")) {
    const std::string r = a.str("frames");
    const auto colon = r.find(':');
    try {
      first = std::stoi(r.substr(0, colon));
      last = colon == std::string::npos ? first : std::stoi(r.substr(colon + 1));
    } catch (const std::exception&) {
      throw BadInput("--frames: '" + r + "' is not a frame or a range A:B");
    }
  }
  size_t in_range = 0;
  for (size_t f = 0; f < kp.num_frames(); ++f) {
    if (kp.frames[f] < first || kp.frames[f] > last) continue;
    if (in_range++ % size_t(every) != 0) continue;
    model::Frame fr;
    fr.session = "render", fr.individual = ko.individual.empty() ? "rat" : ko.individual, fr.frame = kp.frames[f];
    fr.keypoints = Eigen::MatrixXd::Zero(cm.K(), 3);
    fr.observed.assign(cm.K(), false);
    for (int k = 0; k < cm.K(); ++k)
      if (kp.is_observed(f, k)) {
        fr.observed[k] = true;
        for (int c = 0; c < 3; ++c) fr.keypoints(k, c) = kp.point(f, k)[c];
      }
    frames.push_back(std::move(fr));
  }
  if (frames.empty()) throw BadInput("--frames: no frame of " + kp_path + " in the range");
  const FrameSurfaces fs_ = frame_surfaces(*m, frames);
  if (fs_.frames.empty()) throw BadInput(kp_path + ": no frame with enough keypoints for a surface");
  if (crop)
    for (size_t i = 0; i < cams.size(); ++i) {
      const PinholeCamera full = cams[i];
      cams[i] = cropped_to(full, fs_.surfaces, crop_margin);
      std::printf("render: %s cut to %ux%u at (%.0f, %.0f)\n", names[i].c_str(), cams[i].width, cams[i].height,
                  full.cx - cams[i].cx, full.cy - cams[i].cy);
    }
  std::unique_ptr<VideoFile> video;
  if (!video_path.empty()) video = std::make_unique<VideoFile>(video_path, int(cams[0].width), int(cams[0].height), fps);
  RenderOptions ro;
  ro.background = sm.background;
  int written = 0;
  if (orbit > 0) {
    // A circle 25° above the rat at a distance that frames it, the first camera's intrinsics.
    const Eigen::MatrixXd& V0 = fs_.surfaces[0].vertices;
    const Eigen::Vector3d centre = V0.colwise().mean().transpose();
    const PinholeCamera& c0 = cams[0];
    // The rat's bounding sphere (radius r) spans 40 % of the shorter image side: fx r / d = 0.4 min(w, h).
    const double r = (V0.rowwise() - centre.transpose()).rowwise().norm().maxCoeff();
    const double dist = std::max(c0.fx * r / (0.4 * std::min(c0.width, c0.height)), 2 * c0.near + r);
    const double el = 25.0 * M_PI / 180;
    std::vector<Image> seq(a.on("strip") ? orbit : 0);
    for (auto& q : seq)
      q = Image{int(c0.width * fs_.frames.size()), int(c0.height),
                std::vector<float>(size_t(c0.width) * fs_.frames.size() * c0.height * 3)};
    for (size_t k = 0; k < fs_.frames.size(); ++k) {
      const WorldGaussians w = sm.world(F, fs_.surfaces[k]);
      Image strip{int(c0.width * orbit), int(c0.height), std::vector<float>(size_t(c0.width) * orbit * c0.height * 3)};
      for (long i = 0; i < orbit; ++i) {
        const double az = 2 * M_PI * double(i) / double(orbit);
        const Eigen::Vector3d eye = centre + dist * Eigen::Vector3d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
        const PinholeCamera c = look_at(c0, eye, centre);
        const std::string stem = (fs::path(out) / "orbit" / (padded(fs_.frames[k]) + "_" + std::to_string(i))).string();
        const Image im = write_view(*be, c, w, ro, stem, a.on("exr"));
        for (int y = 0; y < im.height; ++y)
          std::copy_n(im.rgb.begin() + size_t(y) * im.width * 3, size_t(im.width) * 3,
                      strip.rgb.begin() + (size_t(y) * strip.width + size_t(i) * im.width) * 3);
        if (!seq.empty())
          for (int y = 0; y < im.height; ++y)
            std::copy_n(im.rgb.begin() + size_t(y) * im.width * 3, size_t(im.width) * 3,
                        seq[i].rgb.begin() + (size_t(y) * seq[i].width + k * im.width) * 3);
        ++written;
      }
      write_png((fs::path(out) / "orbit" / (padded(fs_.frames[k]) + "_strip.png")).string(), strip);
    }
    for (size_t i = 0; i < seq.size(); ++i)
      write_png((fs::path(out) / "orbit" / ("sequence_" + std::to_string(i) + ".png")).string(), seq[i]);
  } else {
    const bool strip = a.on("strip");
    std::vector<Image> strips(cams.size());
    for (size_t c = 0; c < cams.size() && strip; ++c)
      strips[c] = Image{int(cams[c].width * fs_.frames.size()), int(cams[c].height),
                        std::vector<float>(size_t(cams[c].width) * fs_.frames.size() * cams[c].height * 3)};
    for (size_t k = 0; k < fs_.frames.size(); ++k) {
      const WorldGaussians w = sm.world(F, fs_.surfaces[k]);
      for (size_t c = 0; c < cams.size(); ++c) {
        const Image im =
            write_view(*be, cams[c], w, ro, (fs::path(out) / names[c] / padded(fs_.frames[k])).string(), a.on("exr"));
        if (strip)
          for (int y = 0; y < im.height; ++y)
            std::copy_n(im.rgb.begin() + size_t(y) * im.width * 3, size_t(im.width) * 3,
                        strips[c].rgb.begin() + (size_t(y) * strips[c].width + k * im.width) * 3);
        if (video) video->add(im);
        ++written;
      }
    }
    for (size_t c = 0; c < cams.size() && strip; ++c) write_png((fs::path(out) / names[c] / "strip.png").string(), strips[c]);
  }
  if (video) {
    video->commit();
    std::printf("render: wrote %s (%d frames at %g fps)\n", video_path.c_str(), video->frames(), fps);
  }
  std::printf("render: %zu frames (%d without enough keypoints), wrote %d PNGs in %s\n", fs_.frames.size(), fs_.skipped,
              written, out.c_str());
  return kExitOk;
}

const CommandRegistration registration("render", {"render GaussianRat offscreen from keypoints (PNG, orbit views)", run});

}  // namespace
}  // namespace ratbody::cli

// ratbody view: an offscreen film of a predicted mesh sequence (a folder of `ratbody predict --meshes`), rendered
// on the CPU: a camera at a fixed place framing the whole sequence, or with --turntable one orbit about it while
// the sequence plays. An MP4 or one PNG per frame.
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>

#include "cli/args.hpp"
#include "cli/command.hpp"
#include "cli/predict_inputs.hpp"
#include "cli/progress.hpp"
#include "cli/surfaces_folder.hpp"
#include "ratbody/geom/camera_projection.hpp"
#include "ratbody/geom/overlay_raster.hpp"
#include "ratbody/splat/camera.hpp"
#include "ratbody/splat/video.hpp"

namespace ratbody::cli {
namespace {
namespace fs = std::filesystem;

constexpr double kPi = 3.14159265358979323846;

int run(const std::vector<std::string>& argv) {
  Args a("view", "Render a predicted mesh sequence offscreen (CPU): a fixed view framing it, or a turntable orbiting it while it plays.");
  a.required_option("surfaces", "a folder of `ratbody predict --meshes`")
      .required_option("out", "output file FILE.mp4, or an output folder (created) for one PNG per frame (FRAME.png)")
      .flag("turntable", "the camera orbits the rat once over the sequence (without: it stays at --azimuth)")
      .option("size", "640x480", "WxH of the pictures")
      .option("azimuth", "-90", "degrees about +z of the camera (-90: from -y, the rat's side when it faces +x); the orbit's start")
      .option("elevation", "25", "degrees of the camera above the horizontal")
      .option("frames", "", "A:B: only the frames numbered A to B-1")
      .option("fps", "30", "frames per second of an MP4")
      .flag("overwrite", "replace --out when it exists");
  if (!a.parse(argv)) return kExitOk;
  const SurfacesFolder folder = read_surfaces_folder(a.str("surfaces"));
  const std::string out = a.str("out");
  int W = 0, H = 0;
  char x = 0, extra = 0;
  if (std::sscanf(a.str("size").c_str(), "%d%c%d%c", &W, &x, &H, &extra) != 3 || x != 'x' || W < 16 || H < 16 || W > 8192 || H > 8192)
    throw BadInput("view: --size expects WxH (16..8192), got '" + a.str("size") + "'");
  const double fps = a.number_in("fps", 0, 1000, Ends::open_low);
  const double azimuth = a.number_in("azimuth", -3600, 3600) * kPi / 180;
  const double elevation = a.number("elevation") * kPi / 180;
  if (!(std::abs(elevation) < kPi / 2)) throw BadInput("view: --elevation must be between -90 and 90 degrees");
  std::vector<int> frames;
  const std::optional<FrameRange> range = a.given("frames") ? std::optional(parse_frame_range(a.str("frames"))) : std::nullopt;
  for (const auto& [f, p] : folder.meshes)
    if (!range || range->contains(f)) frames.push_back(f);
  if (frames.empty()) throw BadInput("view: --frames " + range->text() + " holds none of the meshes' frames");
  const bool mp4 = fs::path(out).extension() == ".mp4";
  std::error_code ec;
  if (fs::exists(out, ec) && !a.on("overwrite")) throw BadInput("--out " + out + ": exists (pass --overwrite to replace it)");
  if (mp4 && fs::exists(out, ec) && fs::is_directory(out, ec)) throw BadInput("--out " + out + ": is a folder");
  const fs::path parent = fs::absolute(out).parent_path();
  if (!fs::is_directory(parent, ec)) throw BadInput("--out " + out + ": its folder " + parent.string() + " does not exist");

  // One camera distance for the whole sequence: the sphere about the bounding box of every frame's vertices just
  // inside the shorter side, so the rat's motion is seen against a still frame and never leaves it.
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(INFINITY), hi = -lo;
  std::vector<Eigen::MatrixXd> meshes;
  for (int f : frames) {
    meshes.push_back(folder.vertices(f));
    lo = lo.cwiseMin(meshes.back().colwise().minCoeff().transpose());
    hi = hi.cwiseMax(meshes.back().colwise().maxCoeff().transpose());
  }
  const Eigen::Vector3d centre = (lo + hi) / 2;
  const double radius = std::max((hi - lo).norm() / 2, 1.0);
  const double f_px = 0.5 * std::min(W, H) / std::tan(25.0 * kPi / 180);  // 50° across the shorter side
  const double distance = radius / std::sin(0.95 * 25.0 * kPi / 180);

  // Written whole or not at all: the MP4 through VideoFile, PNGs into a staging folder renamed at the end.
  std::unique_ptr<splat::VideoFile> video;
  const fs::path stage = fs::path(out).string() + ".partial";
  struct Cleanup {
    fs::path dir;
    bool keep = false;
    ~Cleanup() {
      std::error_code e;
      if (!keep && !dir.empty()) fs::remove_all(dir, e);
    }
  } cleanup;
  if (mp4) {
    video = std::make_unique<splat::VideoFile>(out, W, H, fps);  // a temporary renamed on commit
  } else {
    fs::remove_all(stage);
    fs::create_directories(stage);
    cleanup.dir = stage;
  }
  Progress progress("view", frames.size());
  for (size_t k = 0; k < frames.size(); ++k) {
    const double az = azimuth + (a.on("turntable") ? 2 * kPi * double(k) / double(frames.size()) : 0.0);
    const Eigen::Vector3d eye =
        centre + distance * Eigen::Vector3d(std::cos(elevation) * std::cos(az), std::cos(elevation) * std::sin(az), std::sin(elevation));
    const geom::DistortedPinhole cam = geom::look_at(eye, centre, W, H, f_px, f_px, (W - 1) / 2.0, (H - 1) / 2.0);
    const geom::SurfaceLayer L = geom::rasterize_projected(geom::project_points(cam, meshes[k]), folder.faces, W, H);
    splat::Image im{W, H, std::vector<float>(size_t(W) * H * 3, 1.0f)};
    for (size_t p = 0; p < L.face.size(); ++p) {
      if (L.face[p] < 0) continue;
      const float shade = 0.25f + 0.75f * L.facing[p];
      im.rgb[3 * p] = 0.85f * shade, im.rgb[3 * p + 1] = 0.62f * shade, im.rgb[3 * p + 2] = 0.45f * shade;
    }
    if (video) {
      video->add(im);
    } else {
      char name[32];
      std::snprintf(name, sizeof name, "%06d.png", frames[k]);
      splat::write_png((stage / name).string(), im);
    }
    progress.advance(1);
  }
  progress.finish();
  if (video) {
    video->commit();
  } else {
    if (a.on("overwrite")) fs::remove_all(out);
    fs::rename(stage, out);
    cleanup.keep = true;
  }
  std::printf("view: %zu frames%s, wrote %s\n", frames.size(), a.on("turntable") ? " (one orbit)" : "", out.c_str());
  return kExitOk;
}

const CommandRegistration registration("view", {"render a predicted mesh sequence offscreen (turntable MP4 or PNGs)", run});

}  // namespace
}  // namespace ratbody::cli

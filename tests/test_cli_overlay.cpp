// ratbody overlay and ratbody view, end to end through the built tool on a short simulated session: the dome's
// colour images made into MP4s (one per camera), the shipped model's surfaces drawn over them. The drawn surface
// must cover the simulator's own mask of the rat, the keypoints must be drawn where the calibration (OpenCV's
// projectPoints, with the lens distortion) puts the true keypoints, a file in other units and axes (with its
// calibration in them) must give the same pictures, and every bad input is exit 2 naming it with nothing written.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <opencv2/calib3d.hpp>
#include <set>

#include "ratbody/data/calibration.hpp"
#include "ratbody/io/keypoints.hpp"
#include "ratbody/splat/camera.hpp"
#include "ratbody/splat/video.hpp"
#include "ratbody/splat/video_reader.hpp"
#include "support/files.hpp"
#include "support/run_cli.hpp"

using namespace ratbody;
namespace fs = std::filesystem;

namespace {

constexpr int kFrames = 6;
const std::vector<std::string> kCameras = {"cam00", "cam03", "cam07"};

// The simulated session (160x120, 6 frames of s07w), its videos, and predict's meshes with the shipped model.
struct Session {
  std::string data, surfaces, calibration;
  std::map<std::string, std::string> videos;
  std::string video_args() const {
    std::string s;
    for (const auto& [cam, path] : videos) s += " --video " + cam + "=" + path;
    return s;
  }
};

std::string frame_png(int frame) {
  char b[16];
  std::snprintf(b, sizeof b, "%06d.png", frame);
  return b;
}

void write_video(const std::string& path, const std::vector<splat::Image>& frames) {
  splat::VideoFile v(path, frames[0].width, frames[0].height, 30.0);
  for (const auto& f : frames) v.add(f);
  v.commit();
}

const Session& session() {
  static const Session s = [] {
    Session s;
    const std::string root = test::temp_path("overlay_session");
    fs::remove_all(root);
    fs::create_directories(root);
    s.data = root + "/data";
    s.calibration = s.data + "/calibration.toml";
    auto r = test::run_cli("simulate --out " + s.data + " --preset small --images --frames " + std::to_string(kFrames));
    EXPECT_EQ(r.code, 0) << r.out;
    for (const auto& cam : kCameras) {
      std::vector<splat::Image> frames;
      for (int f = 0; f < kFrames; ++f) frames.push_back(splat::read_image(s.data + "/images/s07w/" + cam + "/" + frame_png(f)));
      s.videos[cam] = root + "/" + cam + ".mp4";
      write_video(s.videos[cam], frames);
    }
    s.surfaces = root + "/surfaces";
    r = test::run_cli("predict --backend ref --keypoints " + s.data + " --session s07w --meshes --out " + s.surfaces);
    EXPECT_EQ(r.code, 0) << r.out;
    return s;
  }();
  return s;
}

std::string fresh(const std::string& name) {
  const std::string p = test::temp_path(name);
  fs::remove_all(p);
  return p;
}

// The calibration's projection of world points (OpenCV, with the distortion): the test's own oracle.
std::vector<cv::Point2d> project(const data::CameraCalibration& c, const std::vector<cv::Point3d>& X) {
  cv::Mat K(3, 3, CV_64F), dist(1, 5, CV_64F), rvec(3, 1, CV_64F), tvec(3, 1, CV_64F);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) K.at<double>(i, j) = c.matrix[i][j];
  for (int i = 0; i < 5; ++i) dist.at<double>(i) = c.distortions[i];
  for (int i = 0; i < 3; ++i) rvec.at<double>(i) = c.rotation[i], tvec.at<double>(i) = c.translation[i];
  std::vector<cv::Point2d> px;
  cv::projectPoints(X, rvec, tvec, K, dist, px);
  return px;
}

std::array<float, 3> palette(const std::string& name) {
  if (name.ends_with("_left")) return {0, 1, 0};
  if (name.ends_with("_right")) return {1, 0, 1};
  if (name == "nose") return {1, 1, 0};
  return {0, 1, 1};
}

splat::Image video_frame(const std::string& path, int frame) {
  splat::VideoReader r(path);
  for (int i = 0; i < frame; ++i) r.skip();
  return r.next();
}

std::vector<std::string> files_in(const std::string& dir) {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

}  // namespace

TEST(CliOverlay, SurfaceCoversTheRatAndKeypointsSitOnTheirTruePixels) {
  const Session& s = session();
  const std::string out = fresh("overlay_out");
  const auto r = test::run_cli("overlay --surfaces " + s.surfaces + " --calibration " + s.calibration + s.video_args() + " --out " + out);
  ASSERT_EQ(r.code, 0) << r.out;
  const data::Calibration cal = data::read_calibration(s.calibration);
  io::KeypointReadOptions ko;
  ko.session = "s07w";
  const io::KeypointTrack truth = io::read_keypoints(s.data, io::KeypointFormat::ratbody, std::nullopt, ko);
  ASSERT_EQ(truth.num_frames(), size_t(kFrames));
  // Three stills per camera (frames 0, 2 or 3, 5) and one MP4 of every frame.
  const std::vector<int> still_frames = {0, 3, 5};
  double iou_sum = 0, iou_min = 1;
  int stills = 0, keypoints_checked = 0;
  for (const auto& cam : kCameras) {
    splat::VideoReader mp4(out + "/" + cam + ".mp4");
    EXPECT_EQ(mp4.frames(), kFrames) << cam;
    EXPECT_EQ(mp4.width(), 160);
    const data::CameraCalibration& cc = splat::find_camera(cal, cam, s.calibration);
    for (int f : still_frames) {
      const std::string still = out + "/" + cam + "_" + frame_png(f);
      ASSERT_TRUE(fs::exists(still)) << still << "\n" << r.out;
      const splat::Image drawn = splat::read_image(still, 160, 120);
      const splat::Image before = video_frame(s.videos.at(cam), f);
      const std::vector<float> mask = splat::read_mask(s.data + "/masks/s07w/" + cam + "/" + frame_png(f), 160, 120);
      std::vector<cv::Point3d> X;
      for (size_t k = 0; k < truth.num_keypoints(); ++k) {
        const float* p = truth.point(size_t(f), k);
        X.emplace_back(p[0], p[1], p[2]);
      }
      const auto px = project(cc, X);
      // Keypoint discs (radius 2 at this size, ringed) are left out of the surface's comparison.
      auto near_keypoint = [&](int x, int y) {
        for (const auto& q : px)
          if (std::hypot(x - q.x, y - q.y) <= 3.5) return true;
        return false;
      };
      size_t both = 0, either = 0;
      for (int y = 0; y < 120; ++y)
        for (int x = 0; x < 160; ++x) {
          if (near_keypoint(x, y)) continue;
          const size_t i = size_t(y) * 160 + x;
          bool changed = false;
          for (int c = 0; c < 3; ++c) changed |= std::lround(255 * drawn.rgb[3 * i + c]) != std::lround(255 * before.rgb[3 * i + c]);
          const bool rat = mask[i] > 0;
          both += changed && rat, either += changed || rat;
        }
      ASSERT_GT(either, 0u);
      const double iou = double(both) / double(either);
      iou_sum += iou, iou_min = std::min(iou_min, iou), ++stills;
      EXPECT_GT(iou, 0.55) << still;
      // Each keypoint's centre pixel has its colour, unless another keypoint's disc lies over it.
      for (size_t k = 0; k < px.size(); ++k) {
        const int x = int(std::lround(px[k].x)), y = int(std::lround(px[k].y));
        if (x < 3 || y < 3 || x >= 157 || y >= 117) continue;
        bool crowded = false;
        for (size_t j = k + 1; j < px.size(); ++j) crowded |= std::hypot(px[j].x - px[k].x, px[j].y - px[k].y) < 3.5;
        if (crowded) continue;
        const auto want = palette(truth.keypoint_names[k]);
        for (int c = 0; c < 3; ++c)
          EXPECT_EQ(drawn.rgb[(size_t(y) * 160 + x) * 3 + c], want[c]) << still << " " << truth.keypoint_names[k] << " at " << x << "," << y;
        ++keypoints_checked;
      }
    }
  }
  EXPECT_GT(keypoints_checked, 3 * 3 * 5);
  std::printf("overlay: surface against the rat's mask over %d stills: IoU mean %.3f, min %.3f; %d keypoints at their pixels\n", stills,
              iou_sum / stills, iou_min, keypoints_checked);
}

TEST(CliOverlay, PredictingFromKeypointsDrawsTheSamePicturesAsPredictsFolder) {
  const Session& s = session();
  const std::string a = fresh("overlay_from_folder"), b = fresh("overlay_from_keypoints");
  const std::string videos = " --video cam03=" + s.videos.at("cam03") + " --frames 1:4 --stills 2";
  // predict of the same frames (a new rat's size is read off the frames predicted).
  const std::string part = fresh("overlay_part_surfaces");
  auto r = test::run_cli("predict --backend ref --keypoints " + s.data + " --session s07w --meshes --frames 1:4 --out " + part);
  ASSERT_EQ(r.code, 0) << r.out;
  r = test::run_cli("overlay --surfaces " + part + " --calibration " + s.calibration + videos + " --out " + a);
  ASSERT_EQ(r.code, 0) << r.out;
  r = test::run_cli("overlay --backend ref --keypoints " + s.data + " --session s07w --calibration " + s.calibration + videos + " --out " + b);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("shipped model"), std::string::npos) << r.out;
  EXPECT_EQ(files_in(a), (std::vector<std::string>{"cam03.mp4", "cam03_000001.png", "cam03_000003.png"}));
  EXPECT_EQ(files_in(b), (std::vector<std::string>{"cam03.mp4", "cam03_000001.png", "cam03_000003.png", "surfaces"}));
  EXPECT_TRUE(fs::exists(b + "/surfaces/surface.json"));
  EXPECT_EQ(splat::VideoReader(a + "/cam03.mp4").frames(), 3);
  for (const char* still : {"/cam03_000001.png", "/cam03_000003.png"})
    EXPECT_TRUE(test::read_file(a + still) == test::read_file(b + still)) << still << " differs";
  // A folder of the camera's frames as images reads as its video.
  const std::string c = fresh("overlay_from_image_folder");
  r = test::run_cli("overlay --surfaces " + part + " --calibration " + s.calibration + " --video cam03=" + s.data +
                    "/images/s07w/cam03 --frames 1:4 --stills 2 --out " + c);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_EQ(splat::VideoReader(c + "/cam03.mp4").frames(), 3);
  EXPECT_EQ(files_in(c), files_in(a));
  // A second run into a folder that holds outputs is refused; --overwrite replaces them.
  r = test::run_cli("overlay --surfaces " + s.surfaces + " --calibration " + s.calibration + videos + " --out " + a);
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("--overwrite"), std::string::npos) << r.out;
  r = test::run_cli("overlay --surfaces " + s.surfaces + " --calibration " + s.calibration + videos + " --out " + a + " --overwrite");
  EXPECT_EQ(r.code, 0) << r.out;
}

TEST(CliOverlay, BadVideosAreRefusedNamingThemAndNothingIsWritten) {
  const Session& s = session();
  const std::string dir = test::temp_path("overlay_bad_inputs");
  fs::create_directories(dir);
  // Too few frames, and the wrong size.
  std::vector<splat::Image> short_clip;
  for (int f = 0; f < kFrames - 2; ++f) short_clip.push_back(splat::read_image(s.data + "/images/s07w/cam00/" + frame_png(f)));
  write_video(dir + "/short.mp4", short_clip);
  write_video(dir + "/small.mp4", std::vector<splat::Image>(kFrames, splat::Image{80, 60, std::vector<float>(80 * 60 * 3, 0.5f)}));
  const struct {
    std::string video, named;
  } cases[] = {{"cam00=" + dir + "/short.mp4", "has 4 frames, the keypoint file 6"},
               {"cam00=" + dir + "/small.mp4", "is 80x60, camera cam00"},
               {"cam99=" + s.videos.at("cam00"), "cam99"},
               {"cam00=" + dir + "/missing.mp4", dir + "/missing.mp4: no such video file"},
               {"cam00", "expected CAM=FILE"}};
  for (const auto& c : cases) {
    const std::string out = fresh("overlay_bad_out");
    const auto r = test::run_cli("overlay --surfaces " + s.surfaces + " --calibration " + s.calibration + " --video " + c.video + " --out " + out);
    EXPECT_EQ(r.code, 2) << c.video << ": " << r.out;
    EXPECT_NE(r.out.find(c.named), std::string::npos) << c.video << ": " << r.out;
    EXPECT_FALSE(fs::exists(out)) << c.video;
  }
  // --frames: only the asked frames must be in the video. The 4-frame clip draws frames 1 to 3 of the 6-frame
  // file; asked for frames 2 to 5 it is refused, naming the video, its frame count and the range.
  {
    const std::string part = fresh("overlay_short_video_part");
    const auto ok = test::run_cli("overlay --surfaces " + s.surfaces + " --calibration " + s.calibration + " --video cam00=" + dir +
                                  "/short.mp4 --frames 1:4 --stills 1 --out " + part);
    ASSERT_EQ(ok.code, 0) << ok.out;
    EXPECT_EQ(splat::VideoReader(part + "/cam00.mp4").frames(), 3);
    const std::string bad = fresh("overlay_short_video_bad");
    const auto no = test::run_cli("overlay --surfaces " + s.surfaces + " --calibration " + s.calibration + " --video cam00=" + dir +
                                  "/short.mp4 --frames 2:6 --out " + bad);
    EXPECT_EQ(no.code, 2) << no.out;
    EXPECT_NE(no.out.find("--video cam00=" + dir + "/short.mp4: has 4 frames, --frames 2:6 asks for frames 2 to 5"), std::string::npos) << no.out;
    EXPECT_FALSE(fs::exists(bad));
  }
  // A good video beside a bad one: still nothing written, the good one's MP4 included.
  const std::string out = fresh("overlay_bad_out");
  const auto r = test::run_cli("overlay --surfaces " + s.surfaces + " --calibration " + s.calibration + s.video_args() + " --video cam01=" +
                               dir + "/short.mp4 --out " + out);
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_FALSE(fs::exists(out));
  // A folder predict wrote without meshes.
  const std::string points_only = fresh("overlay_points_only");
  ASSERT_EQ(test::run_cli("predict --backend ref --keypoints " + s.data + " --session s07w --frames 0:2 --out " + points_only).code, 0);
  const auto p = test::run_cli("overlay --surfaces " + points_only + " --calibration " + s.calibration + s.video_args() + " --out " + out);
  EXPECT_EQ(p.code, 2) << p.out;
  EXPECT_NE(p.out.find("--meshes"), std::string::npos) << p.out;
  EXPECT_FALSE(fs::exists(out));
}

TEST(CliView, TurntableOrbitsTheSequence) {
  const Session& s = session();
  const std::string mp4 = fresh("view.mp4"), pngs = fresh("view_frames");
  auto r = test::run_cli("view --surfaces " + s.surfaces + " --out " + mp4 + " --turntable --size 96x64");
  ASSERT_EQ(r.code, 0) << r.out;
  splat::VideoReader v(mp4);
  EXPECT_EQ(v.frames(), kFrames);
  EXPECT_EQ(v.width(), 96);
  EXPECT_EQ(v.height(), 64);
  r = test::run_cli("view --surfaces " + s.surfaces + " --out " + pngs + " --turntable --size 96x64");
  ASSERT_EQ(r.code, 0) << r.out;
  ASSERT_EQ(files_in(pngs).size(), size_t(kFrames));
  // The rat is in every picture, and the orbit shows it from other sides: the silhouettes differ.
  std::set<std::vector<bool>> silhouettes;
  for (int f = 0; f < kFrames; ++f) {
    const splat::Image im = splat::read_image(pngs + "/" + frame_png(f), 96, 64);
    std::vector<bool> sil(96 * 64);
    size_t n = 0;
    for (size_t i = 0; i < sil.size(); ++i) n += sil[i] = im.rgb[3 * i] < 1.0f || im.rgb[3 * i + 2] < 1.0f;
    EXPECT_GT(n, 96u * 64 / 50) << "frame " << f;
    EXPECT_LT(n, 96u * 64 / 2) << "frame " << f;
    silhouettes.insert(sil);
  }
  EXPECT_EQ(silhouettes.size(), size_t(kFrames));
  // An --out that exists is refused without --overwrite.
  r = test::run_cli("view --surfaces " + s.surfaces + " --out " + pngs);
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find(pngs), std::string::npos) << r.out;
  r = test::run_cli("view --surfaces " + s.data + " --out " + fresh("view_bad.mp4"));
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("surface.json"), std::string::npos) << r.out;
}

TEST(CliOverlay, AFileInCentimetresWithYUpDrawsTheSamePictures) {
  // The session as a lab might have it: an Anipose CSV in cm with +y up, and its calibration in the same frame and
  // units (x_cam = R' X + t' with X in cm). predict turns it into mm, +z up; overlay must turn the surface back.
  const Session& s = session();
  io::KeypointReadOptions ko;
  ko.session = "s07w";
  const io::KeypointTrack truth = io::read_keypoints(s.data, io::KeypointFormat::ratbody, std::nullopt, ko);
  std::string csv;
  for (const auto& n : truth.keypoint_names) csv += n + "_x," + n + "_y," + n + "_z,";
  csv += "fnum\n";
  for (size_t f = 0; f < truth.num_frames(); ++f) {
    for (size_t k = 0; k < truth.num_keypoints(); ++k) {
      const float* p = truth.point(f, k);  // ratbody (X, Y, Z) mm -> file (X, Z, -Y) cm
      char b[96];
      std::snprintf(b, sizeof b, "%.9g,%.9g,%.9g,", p[0] / 10.0, p[2] / 10.0, -p[1] / 10.0);
      csv += b;
    }
    csv += std::to_string(truth.frames[f]) + "\n";
  }
  const std::string csv_path = test::write_text("overlay_cm_y_up.csv", csv);
  data::Calibration cal = data::read_calibration(s.calibration);
  Eigen::Matrix3d M;  // file -> ratbody axes: (x, -z, y)
  M << 1, 0, 0, 0, 0, -1, 0, 1, 0;
  for (auto& c : cal.cameras) {
    const Eigen::Vector3d r(c.rotation[0], c.rotation[1], c.rotation[2]);
    const Eigen::AngleAxisd aa(Eigen::Matrix3d(Eigen::AngleAxisd(r.norm(), r.normalized()).toRotationMatrix() * M));
    const Eigen::Vector3d r2 = aa.axis() * aa.angle();
    for (int i = 0; i < 3; ++i) c.rotation[i] = r2[i], c.translation[i] /= 10.0;
  }
  const std::string cal_path = test::temp_path("overlay_cm_y_up.toml");
  data::write_calibration(cal_path, cal);

  const std::string videos = " --video cam03=" + s.videos.at("cam03") + " --video cam07=" + s.videos.at("cam07");
  const std::string plain = fresh("overlay_plain"), lab = fresh("overlay_cm_y_up");
  auto r = test::run_cli("overlay --surfaces " + s.surfaces + " --calibration " + s.calibration + videos + " --out " + plain);
  ASSERT_EQ(r.code, 0) << r.out;
  r = test::run_cli("overlay --backend ref --keypoints " + csv_path + " --units cm --up +y --calibration " + cal_path + videos + " --out " + lab);
  ASSERT_EQ(r.code, 0) << r.out;
  // The same file drawn through the mm, +z-up calibration: the comparison below tells the two apart.
  const std::string wrong = fresh("overlay_cm_y_up_wrong_calibration");
  r = test::run_cli("overlay --backend ref --keypoints " + csv_path + " --units cm --up +y --calibration " + s.calibration + videos +
                    " --out " + wrong);
  ASSERT_EQ(r.code, 0) << r.out;
  auto differing = [](const std::string& a_path, const std::string& b_path) {
    const splat::Image a = splat::read_image(a_path), b = splat::read_image(b_path, a.width, a.height);
    size_t n = 0;
    for (size_t i = 0; i < a.rgb.size(); i += 3) n += a.rgb[i] != b.rgb[i] || a.rgb[i + 1] != b.rgb[i + 1] || a.rgb[i + 2] != b.rgb[i + 2];
    return n;
  };
  size_t most = 0, least_wrong = SIZE_MAX;
  for (const auto& cam : {"cam03", "cam07"})
    for (int f : {0, 3, 5}) {
      const std::string name = std::string("/") + cam + "_" + frame_png(f);
      // float rounding of cm may move a few pixels of the outline
      const size_t d = differing(plain + name, lab + name), w = differing(plain + name, wrong + name);
      EXPECT_LE(d, 20u) << name;
      EXPECT_GT(w, 200u) << name;
      most = std::max(most, d), least_wrong = std::min(least_wrong, w);
    }
  std::printf("cm, +y up: at most %zu pixels differ from the mm, +z-up run (through the mm calibration: at least %zu)\n", most,
              least_wrong);
}

TEST(CliOverlay, AFileThatSamplesTheVideoDrawsOnlyItsFrames) {
  // As DANNCE numbers its predictions with the video frames they were sampled from (sampleID): frames 1, 3 and 5
  // of the 6-frame video.
  const Session& s = session();
  io::KeypointReadOptions ko;
  ko.session = "s07w";
  const io::KeypointTrack truth = io::read_keypoints(s.data, io::KeypointFormat::ratbody, std::nullopt, ko);
  auto anipose = [&](const std::vector<int>& rows, const std::vector<int>& numbers, int untracked = -1) {
    std::string csv;
    for (const auto& n : truth.keypoint_names) csv += n + "_x," + n + "_y," + n + "_z,";
    csv += "fnum\n";
    for (size_t i = 0; i < rows.size(); ++i) {
      for (size_t k = 0; k < truth.num_keypoints(); ++k) {
        const float* p = truth.point(size_t(rows[i]), k);
        csv += numbers[i] == untracked ? ",,," : std::to_string(p[0]) + "," + std::to_string(p[1]) + "," + std::to_string(p[2]) + ",";
      }
      csv += std::to_string(numbers[i]) + "\n";
    }
    return csv;
  };
  const std::string sampled = test::write_text("overlay_sampled.csv", anipose({1, 3, 5}, {1, 3, 5}));
  const std::string out = fresh("overlay_sampled");
  auto r = test::run_cli("overlay --backend ref --keypoints " + sampled + " --calibration " + s.calibration + " --video cam03=" +
                         s.videos.at("cam03") + " --out " + out);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_EQ(splat::VideoReader(out + "/cam03.mp4").frames(), 3);
  EXPECT_EQ(files_in(out), (std::vector<std::string>{"cam03.mp4", "cam03_000001.png", "cam03_000003.png", "cam03_000005.png", "surfaces"}));
  // A frame with no keypoints has no surface: the video's own picture is written for it, and no still.
  const std::string gap = test::write_text("overlay_gap.csv", anipose({1, 3, 5}, {1, 3, 5}, 3));
  const std::string out3 = fresh("overlay_gap");
  r = test::run_cli("overlay --backend ref --keypoints " + gap + " --calibration " + s.calibration + " --video cam03=" +
                    s.videos.at("cam03") + " --out " + out3);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("3 frames of 1 camera (2 views with a surface)"), std::string::npos) << r.out;
  EXPECT_EQ(splat::VideoReader(out3 + "/cam03.mp4").frames(), 3);
  EXPECT_EQ(files_in(out3), (std::vector<std::string>{"cam03.mp4", "cam03_000001.png", "cam03_000005.png", "surfaces"}));
  // A file numbering frames past the video's end is refused.
  const std::string beyond = test::write_text("overlay_beyond.csv", anipose({1, 3, 5}, {1, 3, 9}));
  const std::string out2 = fresh("overlay_beyond");
  r = test::run_cli("overlay --backend ref --keypoints " + beyond + " --calibration " + s.calibration + " --video cam03=" +
                    s.videos.at("cam03") + " --out " + out2);
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("numbers frames up to 9"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(out2));
}

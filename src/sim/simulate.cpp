#include "ratbody/sim/simulate.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <stdexcept>

#include "ratbody/error.hpp"
#include "ratbody/geom/mesh_io.hpp"
#include "ratbody/data/dataset.hpp"
#include "ratbody/atomic_file.hpp"
#include "sim/behaviour.hpp"
#include "sim/dome.hpp"
#include "sim/observe.hpp"
#include "sim/seeds.hpp"
#include "sim/staged_folder.hpp"

namespace ratbody::sim {
namespace fs = std::filesystem;

namespace {

struct RatPlan {
  int age;
  int frames;         // session length
  int manual_stride;  // every n-th frame is manually annotated (0: no markers)
};

struct Preset {
  std::vector<RatPlan> rats;
  int width, height;
};

Preset preset(const SimulateOptions& o) {
  Preset p;
  if (o.preset == "small") {
    p = {{{7, 240, 4}, {11, 240, 4}}, 160, 120};
  } else if (o.preset == "paper") {
    // About 1100 manual frames for the 7 and 11 week rats, as in the paper; 5 and 14 week rats: masks only.
    p = {{{5, 1200, 0}, {7, 4400, 4}, {9, 2200, 4}, {11, 4400, 4}, {14, 1200, 0}}, 640, 480};
  } else {
    throw InputError("--preset: '" + o.preset + "' is not small or paper");
  }
  if (o.width > 0) p.width = o.width, p.height = o.height;
  if (o.frames > 0)
    for (auto& r : p.rats) r.frames = o.frames;
  return p;
}

std::string session_of(int age) {
  char b[32];
  std::snprintf(b, sizeof b, "s%02dw", age);
  return b;
}

// Temporal part k (0..11) of a session of n frames: frames [k n / 12, (k + 1) n / 12 - 1].
data::FrameRange part(const std::string& session, int n, int k) { return {session, k * n / 12, (k + 1) * n / 12 - 1}; }

// The paper's splits (Table 1 and Table A): -a test p1, val p2, train p3-12; -b test p12, val p11, train p1-10.
// A session shorter than 12 frames has empty parts: they are left out (a range holds one frame or more).
void add_split(data::Dataset& d, const std::string& name, const std::vector<std::pair<std::string, int>>& rats, bool b) {
  data::Split s;
  auto add = [](std::vector<data::FrameRange>& to, const data::FrameRange& r) {
    if (r.first <= r.last) to.push_back(r);
  };
  for (const auto& [session, n] : rats) {
    int test = b ? 11 : 0, val = b ? 10 : 1;
    add(s.test, part(session, n, test));
    add(s.val, part(session, n, val));
    data::FrameRange tr = b ? data::FrameRange{session, 0, part(session, n, 9).last} : data::FrameRange{session, part(session, n, 2).first, n - 1};
    add(s.train, tr);
    add(s.train_semi_auto, tr);  // the unlabelled frames of the training parts
  }
  d.splits[name] = s;
}

void write_png(const std::string& path, int w, int h, int type, const void* data) {
  fs::create_directories(fs::path(path).parent_path());
  cv::Mat m(h, w, type, const_cast<void*>(data));
  cv::Mat out = m;
  if (type == CV_8UC3) cv::cvtColor(m, out, cv::COLOR_RGB2BGR);
  write_file_atomically_via(path, [&](const std::string& tmp) { return cv::imwrite(tmp, out); });
}

void write_exr(const std::string& path, int w, int h, const float* data) {
  fs::create_directories(fs::path(path).parent_path());
  cv::Mat m(h, w, CV_32FC1, const_cast<float*>(data));
  write_file_atomically_via(path, [&](const std::string& tmp) { return cv::imwrite(tmp, m); });
}

std::uint64_t mix(std::uint64_t seed, std::uint64_t k) { return mix_seed(seed, k); }  // sim/seeds.hpp

}  // namespace

SimulateSummary simulate(const SimulateOptions& opt) {
  if (opt.out.empty()) throw InputError("--out is required");
  if (!(opt.keypoint_dropout >= 0 && opt.keypoint_dropout <= 1)) throw InputError("--keypoint-dropout must be in 0..1");
  Preset P = preset(opt);
  auto cams = ratdome_cameras(P.width, P.height);
  data::Dataset d;
  d.fps = 60;
  d.keypoint_names = keypoint_names();
  d.calibration = to_calibration(cams);
  SimulateSummary sum;
  StagedFolder stage(opt.out);  // the dataset appears under opt.out when it is whole
  const std::string& root = stage.path();
  long total = 0, done = 0;
  for (const auto& r : P.rats) total += r.frames;
  std::vector<std::pair<std::string, int>> by_age[20];
  bool canonical_written = false;
  // Ground truth for the rats without beads (truth_markers.csv): the marker-bearing rats' markers, named as
  // the model names its points ("rat_7w/d00"), at their places on the shared skin topology. Made from the
  // same seeds as the rats themselves, observed with a random stream of their own: nothing else changes.
  std::vector<Marker> truth_points;
  std::vector<data::TruthMarkerRow> truth_rows;
  bool any_unmarked = false;
  for (const auto& r : P.rats) any_unmarked |= r.manual_stride == 0;
  if (any_unmarked)
    for (const auto& r : P.rats) {
      if (!r.manual_stride) continue;
      Individual src = make_individual(r.age, paper_marker_count(r.age), mix(opt.seed, kSeedIndividual + r.age));
      for (Marker m : src.markers) {
        m.id = src.name + "/" + m.id;
        truth_points.push_back(std::move(m));
      }
    }
  for (size_t ri = 0; ri < P.rats.size(); ++ri) {
    const RatPlan& plan = P.rats[ri];
    Individual ind = make_individual(plan.age, plan.manual_stride ? paper_marker_count(plan.age) : 0, mix(opt.seed, kSeedIndividual + plan.age));
    std::string session = session_of(plan.age);
    if (opt.progress) opt.progress(double(done) / total, "behaviour of " + ind.name);
    SequenceOptions so;
    so.frames = plan.frames;
    so.seed = mix(opt.seed, kSeedBehaviour + plan.age);
    Sequence seq = make_sequence(ind, so);
    d.individuals.push_back({ind.name, double(plan.age), session, seq.reference_frame});
    by_age[plan.age].push_back({session, plan.frames});
    ObserveOptions oo;
    oo.keypoint_noise_mm = opt.keypoint_noise_mm;
    oo.keypoint_dropout = opt.keypoint_dropout;
    oo.colour = opt.images;
    std::mt19937_64 rng(mix(opt.seed, kSeedObserve + plan.age));
    std::mt19937_64 truth_rng(mix(opt.seed, kSeedTruth + plan.age));  // truth_markers.csv only
    const bool truth = !plan.manual_stride && !truth_points.empty();
    if (truth) oo.virtual_points = &truth_points;
    for (int f = 0; f < plan.frames; ++f) {
      const auto& fr = seq.frames[f];
      Surface s = pose_surface(ind, fr.pose, fr.t);
      if (!canonical_written && plan.manual_stride && f == seq.reference_frame) {
        geom::Mesh mesh;
        mesh.V.resize(static_cast<Eigen::Index>(s.vertices.size()), 3);
        mesh.F.resize(static_cast<Eigen::Index>(ind.rig.skin.faces.size()), 3);
        for (size_t i = 0; i < s.vertices.size(); ++i) mesh.V.row(static_cast<Eigen::Index>(i)) = s.vertices[i].transpose();
        for (size_t i = 0; i < ind.rig.skin.faces.size(); ++i)
          for (int k = 0; k < 3; ++k) mesh.F(static_cast<Eigen::Index>(i), k) = ind.rig.skin.faces[i][k];
        geom::write_ply((fs::path(root) / "canonical.ply").string(), mesh);
        canonical_written = true;
      }
      FrameObservation o = observe(ind, s, cams, oo, rng);
      for (size_t k = 0; k < o.keypoint_measured.size(); ++k) {
        if (!o.keypoint_observed[k]) continue;  // a detector failure: no row
        const auto& p = o.keypoint_measured[k];
        d.keypoints.push_back({session, f, ind.name, d.keypoint_names[k], p.x(), p.y(), p.z()});
      }
      if (truth) {
        auto measured = measure_virtual_points(o, oo.marker_noise_mm, truth_rng);
        for (size_t m = 0; m < truth_points.size(); ++m)
          if (o.virtual_cameras[m] >= 2)  // triangulated, as a bead would be
            truth_rows.push_back({session, f, ind.name, truth_points[m].id, measured[m].x(), measured[m].y(), measured[m].z()});
      }
      if (plan.manual_stride) {
        bool manual = f % plan.manual_stride == 0;
        std::vector<data::MarkerRow> rows;
        for (size_t m = 0; m < ind.markers.size(); ++m) {
          if (o.marker_cameras[m] < 2) continue;  // not triangulated
          const auto& p = o.marker_measured[m];
          rows.push_back({session, f, ind.name, manual ? ind.markers[m].id : "", p.x(), p.y(), p.z(), manual ? "manual" : "unlabelled"});
        }
        // Unlabelled beads come without identity: their order says nothing either.
        if (!manual) std::shuffle(rows.begin(), rows.end(), rng);
        d.markers.insert(d.markers.end(), rows.begin(), rows.end());
      }
      for (size_t c = 0; c < cams.size(); ++c) {
        const View& v = o.views[c];
        write_png(data::frame_image_path(root, "masks", session, cams[c].name, f), v.width, v.height, CV_8UC1, v.mask.data());
        ++sum.masks;
        if (opt.images) {
          write_png(data::frame_image_path(root, "images", session, cams[c].name, f), v.width, v.height, CV_8UC3, v.rgb.data());
          ++sum.images;
        }
        if (opt.depth) {
          std::vector<float> d(v.depth.size());
          for (size_t i = 0; i < d.size(); ++i) d[i] = std::isfinite(v.depth[i]) ? v.depth[i] : 0.0f;
          std::string png = data::frame_image_path(root, "depth", session, cams[c].name, f);
          write_exr(png.substr(0, png.size() - 4) + ".exr", v.width, v.height, d.data());
          ++sum.depths;
        }
      }
      ++done;
      if (opt.progress && (f % 10 == 0 || f + 1 == plan.frames)) opt.progress(double(done) / total, "frames of " + ind.name);
    }
    ++sum.individuals;
    ++sum.sessions;
    sum.frames += plan.frames;
  }
  // Splits. D1: one rat (7 w: a, b; 11 w: c, d). D2: both together. D3: train on 7, 9, 11 w; test 5 and 14 w.
  if (!by_age[7].empty()) add_split(d, "D1-a", by_age[7], false), add_split(d, "D1-b", by_age[7], true);
  if (!by_age[11].empty()) add_split(d, "D1-c", by_age[11], false), add_split(d, "D1-d", by_age[11], true);
  if (!by_age[7].empty() && !by_age[11].empty()) {
    auto both = by_age[7];
    both.insert(both.end(), by_age[11].begin(), by_age[11].end());
    add_split(d, "D2-a", both, false);
    add_split(d, "D2-b", both, true);
  }
  if (!by_age[5].empty() && !by_age[14].empty()) {
    data::Split s;
    for (int age : {7, 9, 11})
      for (const auto& [session, n] : by_age[age]) s.train.push_back({session, 0, n - 1});
    for (int age : {5, 14})
      for (const auto& [session, n] : by_age[age]) s.test.push_back({session, 0, n - 1});
    d.splits["D3"] = s;
  }
  data::write_dataset(root, d);
  if (any_unmarked && !truth_points.empty()) data::write_truth_markers(root, truth_rows);
  stage.commit();
  sum.keypoint_rows = static_cast<int>(d.keypoints.size());
  sum.marker_rows = static_cast<int>(d.markers.size());
  sum.truth_marker_rows = static_cast<int>(truth_rows.size());
  if (opt.progress) opt.progress(1.0, "done");
  return sum;
}

void contact_sheet(const SimulateOptions& opt, int frame, const std::string& png_path) {
  Preset P = preset(opt);
  const RatPlan& plan = P.rats.front();
  if (frame < 0 || frame >= plan.frames)
    throw InputError("--contact-sheet: frame " + std::to_string(frame) + " is outside 0.." + std::to_string(plan.frames - 1));
  int w = opt.width > 0 ? opt.width : 320, h = opt.width > 0 ? opt.height : 240;
  auto cams = ratdome_cameras(w, h);
  Individual ind = make_individual(plan.age, paper_marker_count(plan.age), mix(opt.seed, kSeedIndividual + plan.age));
  SequenceOptions so;
  so.frames = frame + 1;
  so.seed = mix(opt.seed, kSeedBehaviour + plan.age);
  Sequence seq = make_sequence(ind, so);
  const auto& fr = seq.frames[frame];
  Surface s = pose_surface(ind, fr.pose, fr.t);
  ObserveOptions oo;
  oo.colour = true;
  std::mt19937_64 rng(1);
  FrameObservation o = observe(ind, s, cams, oo, rng);
  cv::Mat sheet(3 * h, 5 * w, CV_8UC3, cv::Scalar(0, 0, 0));
  for (size_t c = 0; c < cams.size(); ++c) {
    cv::Mat rgb(h, w, CV_8UC3, o.views[c].rgb.data()), tile;
    cv::cvtColor(rgb, tile, cv::COLOR_RGB2BGR);
    // Markers seen by this camera: a ring in the bead's colour; keypoints: green crosses.
    for (size_t m = 0; m < ind.markers.size(); ++m) {
      Eigen::Vector2d p;
      if (!o.marker_seen[c][m] || !cams[c].project(o.marker_truth[m], p)) continue;
      auto b = bead_rgb(ind.markers[m].colour);
      cv::circle(tile, cv::Point(int(p.x()), int(p.y())), 3, cv::Scalar(b[2], b[1], b[0]), 1, cv::LINE_AA);
    }
    for (const auto& k : o.keypoint_truth) {
      Eigen::Vector2d p;
      if (cams[c].project(k, p)) cv::drawMarker(tile, cv::Point(int(p.x()), int(p.y())), cv::Scalar(60, 255, 60), cv::MARKER_CROSS, 7, 1);
    }
    cv::putText(tile, cams[c].name, cv::Point(4, 14), cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
    tile.copyTo(sheet(cv::Rect(int(c % 5) * w, int(c / 5) * h, w, h)));
  }
  char label[128];
  std::snprintf(label, sizeof label, "%s frame %d (%s)", ind.name.c_str(), frame, behaviour_name(fr.behaviour));
  cv::putText(sheet, label, cv::Point(4, 3 * h - 8), cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
  write_file_atomically_via(png_path, [&](const std::string& tmp) { return cv::imwrite(tmp, sheet); });
}

}  // namespace ratbody::sim

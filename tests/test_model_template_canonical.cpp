// The template fallback of S̃ (issue 4, item 5): the welded dm_control skin in the simulator's reference pose,
// fitted onto a rat's reference frame; what build_canonical makes of it; `ratbody train` on a dataset without
// canonical.ply learning well below the ARAP initial guess; the errors when nothing can be placed.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <regex>
#include <sstream>

#include "ratbody/geom/closest_point.hpp"
#include "ratbody/geom/mesh_io.hpp"
#include "ratbody/model/canonical.hpp"
#include "ratbody/model/template_canonical.hpp"
#include "ratbody/sim/reference_template.hpp"
#include "ratbody/sim/simulate.hpp"
#include "sim/rig.hpp"
#include "support/files.hpp"
#include "support/run_cli.hpp"

namespace ratbody {
namespace {
namespace fs = std::filesystem;

int index_of(const std::vector<std::string>& names, const std::string& n) {
  return static_cast<int>(std::find(names.begin(), names.end(), n) - names.begin());
}

TEST(ModelTemplateCanonical, shipped_template_is_what_the_simulator_makes) {
  // assets/template/ is embedded into the library so the model does not run the simulator; it must stay
  // exactly what `ratbody simulate --template` writes, and the model must read it back unchanged.
  const std::string dir = test::temp_path("template_made");
  sim::write_reference_template(dir);
  const std::string shipped = std::string(RATBODY_SOURCE_DIR) + "/assets/template";
  for (const char* f : {"rat_reference_pose.ply", "rat_reference_keypoints.csv"}) {
    const std::string made = test::read_file(dir + "/" + f);
    ASSERT_GT(made.size(), 100u) << f;
    EXPECT_TRUE(made == test::read_file(shipped + "/" + f)) << f << " differs from the simulator's: remake it with "
                                                           << "ratbody simulate --template --out assets/template";
  }
  const geom::Mesh m = geom::read_ply(dir + "/rat_reference_pose.ply");
  const model::RatTemplate& t = model::rat_template();
  EXPECT_EQ(t.surface.V, m.V);
  EXPECT_EQ(t.surface.F, m.F);
  ASSERT_EQ(t.keypoint_names.size(), 10u);
  EXPECT_EQ(t.keypoint_names.front(), "nose");
  EXPECT_EQ(t.keypoint_names.back(), "tail_base");
}

TEST(ModelTemplateCanonical, template_is_the_closed_welded_skin_standing_on_its_hind_feet) {
  const model::RatTemplate& t = model::rat_template();
  const sim::Rig& rig = sim::rodent_rig();
  ASSERT_EQ(t.surface.num_vertices(), static_cast<int>(rig.skin.vertices.size()));
  ASSERT_EQ(t.surface.num_faces(), static_cast<int>(rig.skin.faces.size()));
  geom::validate_mesh(t.surface, "template");
  std::map<std::pair<int, int>, int> edges;
  for (int f = 0; f < t.surface.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) {
      ASSERT_EQ(t.surface.F(f, k), rig.skin.faces[f][k]);
      const int a = t.surface.F(f, k), b = t.surface.F(f, (k + 1) % 3);
      ++edges[{std::min(a, b), std::max(a, b)}];
    }
  for (const auto& [e, n] : edges) ASSERT_GE(n, 2) << "open edge " << e.first << "-" << e.second;
  ASSERT_EQ(t.keypoints.size(), 10u);
  Eigen::MatrixXd P(10, 3);
  for (int i = 0; i < 10; ++i) P.row(i) = geom::surface_point_position(t.surface.V, t.surface.F, t.keypoints[i]).transpose();
  const auto& n = t.keypoint_names;
  const Eigen::RowVector3d nose = P.row(index_of(n, "nose")), tail = P.row(index_of(n, "tail_base"));
  const double floor = t.surface.V.col(2).minCoeff();
  // Rearing: the hind paws near the floor (within a tenth of the nose's height), the front paws lifted well
  // above them, the nose high above the tail base (body axis well above 30°).
  const double height = nose(2) - floor;
  for (const char* paw : {"paw_back_left", "paw_back_right"}) {
    EXPECT_LT(P(index_of(n, paw), 2) - floor, 0.1 * height) << paw;
    for (const char* front : {"paw_front_left", "paw_front_right"})
      EXPECT_GT(P(index_of(n, front), 2) - P(index_of(n, paw), 2), 0.3 * height) << front << " over " << paw;
  }
  const double rise = std::asin((nose(2) - tail(2)) / (nose - tail).norm()) * 180 / M_PI;
  std::printf("template: %d vertices, nose %.1f mm above the floor and %.1f above the tail base, body axis %.0f deg above "
              "horizontal, hind paws %.1f and %.1f mm above the floor\n",
              t.surface.num_vertices(), height, nose(2) - tail(2), rise, P(index_of(n, "paw_back_left"), 2) - floor,
              P(index_of(n, "paw_back_right"), 2) - floor);
  EXPECT_GT(rise, 30.0);
}

// The small preset at a tiny image size (only keypoints, beads and canonical.ply matter here).
struct Small {
  std::string dir;
  data::Dataset d;
  std::vector<model::Frame> all;
};
const Small& small() {
  static const Small s = [] {
    Small x;
    x.dir = test::temp_path("template_small");
    sim::SimulateOptions o;
    o.out = x.dir;
    o.width = o.height = 16;
    sim::simulate(o);
    x.d = data::read_dataset(x.dir);
    x.all = model::dataset_frames(x.d);
    return x;
  }();
  return s;
}

double mean_distance(const geom::Mesh& to, const Eigen::MatrixXd& points) {
  const geom::ClosestPointTree tree(to);
  double sum = 0;
  for (const auto& c : tree.query(points)) sum += c.distance;
  return sum / static_cast<double>(points.rows());
}

TEST(ModelTemplateCanonical, fitted_template_holds_the_reference_keypoints_at_the_data_scale) {
  const Small& s = small();
  const geom::Mesh real = geom::read_mesh(s.dir + "/canonical.ply");  // the 7-week rat's own reference surface
  const auto t = model::template_canonical(s.d, s.all, {"rat_7w"});
  const auto& ind = s.d.individuals.front();
  ASSERT_EQ(ind.individual, "rat_7w");
  EXPECT_EQ(t.individual, "rat_7w");
  EXPECT_EQ(t.frame, ind.reference_frame);
  EXPECT_EQ(t.keypoints_used, 10);
  EXPECT_GT(t.markers_used, 30) << "the frame's beads shape it";
  ASSERT_EQ(t.surface.num_vertices(), model::rat_template().surface.num_vertices());
  geom::validate_mesh(t.surface, "fitted template");

  const auto ref = std::find_if(s.all.begin(), s.all.end(), [&](const model::Frame& f) {
    return f.individual == ind.individual && f.session == ind.reference_session && f.frame == ind.reference_frame;
  });
  ASSERT_NE(ref, s.all.end());
  // The template's own keypoint places sit on the reference keypoints (hard constraints) ...
  const auto& tk = model::rat_template().keypoints;
  const double diag = geom::bounding_box_diagonal(t.surface.V);
  for (int i = 0; i < 10; ++i)
    EXPECT_LT((geom::surface_point_position(t.surface.V, t.surface.F, tk[i]) - ref->keypoints.row(i).transpose()).norm(), 1e-4 * diag)
        << s.d.keypoint_names[i];
  // ... so nose to tail base is the data's, and the similarity alone left them off by some mm (ARAP had work).
  std::printf("fit: scale %.3f, keypoints %.2f mm off after the similarity alone, 0 after ARAP\n", t.scale, t.similarity_residual_mm);
  EXPECT_GT(t.similarity_residual_mm, 1.0);
  // Its size is the rat's: the area of the real reference surface within 4 % (girths differ by a few %).
  const double size_ratio = std::sqrt(geom::surface_area(t.surface) / geom::surface_area(real));
  // Its body is the real reference surface's: the real body vertices' mean distance to it. (Not the tail: no
  // keypoint or bead says where it lies, so it stays as the template holds it.)
  const sim::Rig& rig = sim::rodent_rig();
  std::vector<Eigen::RowVector3d> body;
  for (int v = 0; v < real.num_vertices(); ++v) {
    double tail = 0;
    for (const auto& [b, w] : rig.skin.weights[v]) tail += rig.skin.bone_body[b].rfind("vertebra_C", 0) == 0 ? w : 0;
    if (tail < 0.5) body.push_back(real.V.row(v));
  }
  Eigen::MatrixXd B(static_cast<Eigen::Index>(body.size()), 3);
  for (size_t v = 0; v < body.size(); ++v) B.row(static_cast<Eigen::Index>(v)) = body[v];
  const double gap = mean_distance(t.surface, B);
  std::printf("fit: sqrt(area ratio to canonical.ply) %.3f, canonical.ply's %zu body vertices %.2f mm from it on average\n",
              size_ratio, body.size(), gap);
  EXPECT_NEAR(size_ratio, 1.0, 0.04);
  EXPECT_GT(body.size(), 3000u);
  EXPECT_LT(gap, 2.0);

  // The beads pull the body onto the rat: with the keypoints alone they lie farther from S̃.
  model::TemplateCanonicalOptions keypoints_only;
  keypoints_only.use_markers = false;
  const auto k = model::template_canonical(s.d, s.all, {"rat_7w"}, keypoints_only);
  EXPECT_EQ(k.markers_used, 0);
  // Every bead triangulated in the reference frame (labelled or not), as the fit used them.
  std::vector<Eigen::RowVector3d> rows;
  for (const auto& m : s.d.markers)
    if (m.session == ref->session && m.frame == ref->frame && m.individual == ref->individual) rows.emplace_back(m.x, m.y, m.z);
  Eigen::MatrixXd beads(static_cast<Eigen::Index>(rows.size()), 3);
  for (size_t r = 0; r < rows.size(); ++r) beads.row(static_cast<Eigen::Index>(r)) = rows[r];
  ASSERT_EQ(beads.rows(), t.markers_used);
  const double with = mean_distance(t.surface, beads), without = mean_distance(k.surface, beads);
  std::printf("fit: the reference frame's beads %.2f mm from S̃ (keypoints only: %.2f mm)\n", with, without);
  EXPECT_LT(with, 0.7 * without);

  // build_canonical takes it as it takes canonical.ply: every bead of the rat placed, C ≈ 1 (S̃ is its frame).
  const auto cm = model::build_canonical(s.d, s.all, t.surface, {"rat_7w"});
  EXPECT_EQ(cm.N(), 58);
  ASSERT_EQ(cm.rats.size(), 1u);
  EXPECT_NEAR(cm.rats[0].c_b(0), 1.0, 0.03);
}

TEST(ModelTemplateCanonical, errors_name_the_keypoints_found_when_the_template_cannot_be_placed) {
  // Two rats whose reference frames hold fewer than 3 of the template's keypoints: rat_a's frame 5 only the
  // nose and the tail base, rat_b's frame 3 nothing.
  data::Dataset d;
  d.keypoint_names = model::rat_template().keypoint_names;
  d.individuals = {{"rat_a", 7, "sa", 5}, {"rat_b", 9, "sb", 3}};
  for (int f = 0; f < 8; ++f)
    for (size_t k = 0; k < d.keypoint_names.size(); ++k) {
      const std::string& n = d.keypoint_names[k];
      if (f == 5 && n != "nose" && n != "tail_base") continue;
      d.keypoints.push_back({"sa", f, "rat_a", n, double(k), double(k * k % 7), double(f)});
      if (f != 3) d.keypoints.push_back({"sb", f, "rat_b", n, double(k), double(k * k % 5), double(f)});
    }
  const auto frames = model::dataset_frames(d);
  const std::string e = test::error_of([&] { model::template_canonical(d, frames, {"rat_a"}); });
  EXPECT_NE(e.find("individuals.csv"), std::string::npos) << e;
  EXPECT_NE(e.find("reference_frame"), std::string::npos) << e;
  EXPECT_NE(e.find("rat_a sa frame 5: nose, tail_base"), std::string::npos) << e;
  EXPECT_NE(e.find("rat_b sb frame 3: not in keypoints.csv"), std::string::npos) << e;
  // A third keypoint in rat_a's frame places the template there, on the 3 it has (a skeleton without eyes or
  // paws in that frame still gets its S̃) ...
  d.keypoints.push_back({"sa", 5, "rat_a", "ear_left", 30, 10, 60});
  auto t = model::template_canonical(d, model::dataset_frames(d), {"rat_a"});
  EXPECT_EQ(t.individual, "rat_a");
  EXPECT_EQ(t.keypoints_used, 3);
  // ... and a reference frame with every keypoint is preferred to it, even of a rat not trained on.
  d.individuals[1].reference_frame = 4;
  t = model::template_canonical(d, model::dataset_frames(d), {"rat_a"});
  EXPECT_EQ(t.individual, "rat_b");
  EXPECT_EQ(t.keypoints_used, 10);
  // Keypoint names the template does not know: the error lists what it found.
  const std::vector<std::string> names = {"a", "b", "c", "d", "e", "f", "g", "h", "nose", "tail_base"};
  const std::string e2 = test::error_of([&] {
    model::fit_template(model::rat_template(), names, Eigen::MatrixXd::Random(10, 3), Eigen::MatrixXd(0, 3));
  });
  EXPECT_NE(e2.find("dataset.json"), std::string::npos) << e2;
  EXPECT_NE(e2.find("canonical.ply"), std::string::npos) << e2;
  EXPECT_NE(e2.find("finds 2 (found: nose, tail_base; observed but not the template's: a, b, c"), std::string::npos) << e2;
  // A keypoint not observed is not a constraint, known or not.
  std::vector<bool> observed(10, true);
  observed[8] = false;
  const std::string e3 = test::error_of([&] {
    model::fit_template(model::rat_template(), names, Eigen::MatrixXd::Random(10, 3), observed, Eigen::MatrixXd(0, 3));
  });
  EXPECT_NE(e3.find("finds 1 (found: tail_base;"), std::string::npos) << e3;
}

double figure(const std::string& out, const std::string& pattern) {
  std::smatch m;
  if (!std::regex_search(out, m, std::regex(pattern))) return -1;
  return std::stod(m[1]);
}

TEST(ModelTemplateCanonical, train_without_canonical_ply_learns_well_below_the_arap_guess) {
  const std::string data = test::temp_path("template_cli"), model = test::temp_path("template.safetensors");
  auto r = test::run_cli("simulate --out " + data);
  ASSERT_EQ(r.code, 0) << r.out;
  fs::remove(data + "/canonical.ply");
  r = test::run_cli("train --data " + data + " --split D1-a --out " + model +
                    " --epochs 12 --d 32 --heads 4 --layers 1 --hidden 64 --ct-every 6 --lr 0.002");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("S̃ is the rat template"), std::string::npos) << r.out;
  const double guess = figure(r.out, R"(ARAP initial guess alone: ([0-9.]+) mm)"), best = figure(r.out, R"(best validation ([0-9.]+) mm)");
  std::printf("template S̃, validation: ARAP guess %.2f mm, trained %.2f mm\n", guess, best);
  ASSERT_GT(guess, 0);
  ASSERT_GT(best, 0);
  EXPECT_LT(best, 0.6 * guess) << r.out;

  // Neither canonical.ply nor a usable reference frame: exit 2, naming individuals.csv; no model written.
  const std::string bad = test::temp_path("template_bad"), bad_model = test::temp_path("bad.safetensors");
  fs::create_directories(bad);
  for (const char* f : {"dataset.json", "keypoints.csv", "markers.csv", "splits.json"}) fs::copy_file(data + "/" + f, bad + "/" + f);
  std::string ind = test::read_file(data + "/individuals.csv");
  ind = std::regex_replace(ind, std::regex(R"(,(\d+)\n)"), ",9999\n");
  test::write_text("template_bad/individuals.csv", ind);
  r = test::run_cli("train --data " + bad + " --split D1-a --out " + bad_model + " --epochs 1");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("individuals.csv"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(bad_model));
}

}  // namespace
}  // namespace ratbody

namespace ratbody {
namespace {

// A simulated rat dataset made to look like a DANNCE rat's (issue 19, item 2): no canonical.ply, the eyes
// listed in dataset.json but `keep_eye(session, frame)` decides which frames have eye rows.
const std::string& short_simulation() {
  static const std::string dir = [] {
    const std::string d = test::temp_path("dannce_style_sim");
    const auto r = test::run_cli("simulate --out " + d + " --frames 120");
    EXPECT_EQ(r.code, 0) << r.out;
    return d;
  }();
  return dir;
}

std::string dannce_style_copy(const std::string& name, const std::function<bool(const std::string&, int)>& keep_eye) {
  const std::string& data = short_simulation();
  const std::string copy = test::temp_path(name);
  fs::remove_all(copy);
  fs::create_directories(copy);
  for (const auto& e : fs::directory_iterator(data))
    if (e.path().filename() != "canonical.ply" && e.path().filename() != "keypoints.csv")
      fs::copy(e.path(), copy / e.path().filename(), fs::copy_options::recursive);
  std::istringstream in(test::read_file(data + "/keypoints.csv"));
  std::ofstream out(copy + "/keypoints.csv");
  for (std::string line; std::getline(in, line);) {
    // session,frame,individual,keypoint,x,y,z
    std::vector<std::string> f;
    std::stringstream ls(line);
    for (std::string x; std::getline(ls, x, ',');) f.push_back(x);
    const bool eye = f.size() > 3 && f[3].rfind("eye_", 0) == 0;
    if (!eye || keep_eye(f[0], std::stoi(f[1]))) out << line << "\n";
  }
  return copy;
}

const char* kTinyTrain = " --epochs 1 --d 16 --heads 2 --layers 1 --hidden 32 --arap-iterations 2 --ct-every 0 --backend ref";

TEST(ModelTemplateCanonical, a_dannce_style_rat_dataset_without_eye_rows_trains_as_it_is) {
  const std::string dir = dannce_style_copy("dannce_style_no_eyes", [](const std::string&, int) { return false; });
  const std::string model = test::temp_path("dannce_style_no_eyes.safetensors");
  const auto r = test::run_cli("train --data " + dir + " --split D1-a --out " + model + kTinyTrain);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("no frame observes (eye_left, eye_right): the model leaves them out and uses the other 8"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("S̃ is the rat template"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("8 keypoints,"), std::string::npos) << r.out;  // "canonical surface ... 8 keypoints, N surface points"
  EXPECT_TRUE(fs::exists(model));
}

TEST(ModelTemplateCanonical, eyes_only_in_some_frames_and_in_no_reference_frame_still_train) {
  // The eyes in every 4th frame, never in a reference frame: the template is fitted to the reference frame's 8
  // keypoints, and build_canonical places the eyes from the nearest frame that has them.
  const data::Dataset sim = data::read_dataset(short_simulation());
  const std::string dir = dannce_style_copy("dannce_style_some_eyes", [&](const std::string& session, int frame) {
    for (const auto& ind : sim.individuals)
      if (ind.reference_session == session && ind.reference_frame == frame) return false;
    return frame % 4 == 0;
  });
  const std::string model = test::temp_path("dannce_style_some_eyes.safetensors");
  const auto r = test::run_cli("train --data " + dir + " --split D1-a --out " + model + kTinyTrain);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_EQ(r.out.find("no frame observes"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("S̃ is the rat template"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("8 keypoints, "), std::string::npos) << r.out;  // the fit: "(... frame N: 8 keypoints, M beads"
  EXPECT_NE(r.out.find("10 keypoints,"), std::string::npos) << r.out;  // the model keeps the eyes
  std::smatch fit;
  if (std::regex_search(r.out, fit, std::regex("S̃ is the rat template[^\n]*"))) std::printf("%s\n", fit.str().c_str());
  EXPECT_TRUE(fs::exists(model));
}

}  // namespace
}  // namespace ratbody

// The dm_control rodent: MJCF parsing (classes, ranges), the skin reader and welding, forward kinematics
// against the XML's own nesting, skinning at the bind pose, individuals, markers and keypoints.
#include <gtest/gtest.h>
#include <tinyxml2.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "support/files.hpp"
#include "ratbody/error.hpp"
#include "sim/assets.hpp"
#include "sim/individual.hpp"
#include "sim/mjcf.hpp"
#include "sim/rig.hpp"
#include "sim/skeleton.hpp"
#include "sim/skin.hpp"
#include "sim/skinning.hpp"

using namespace ratbody;
using namespace ratbody::sim;
using ratbody::test::read_file;

namespace {

// The test's own reading of the XML nesting: world position of every site, composing <body pos euler>.
void nested_sites(const tinyxml2::XMLElement* body, const Eigen::Isometry3d& parent,
                  std::map<std::string, Eigen::Vector3d>& out) {
  for (auto* b = body->FirstChildElement("body"); b; b = b->NextSiblingElement("body")) {
    Eigen::Vector3d p(0, 0, 0);
    if (const char* pos = b->Attribute("pos")) std::istringstream(pos) >> p.x() >> p.y() >> p.z();
    Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
    if (const char* e = b->Attribute("euler")) {  // radians, moving xyz
      double a, c, d;
      std::istringstream(e) >> a >> c >> d;
      r = (Eigen::AngleAxisd(a, Eigen::Vector3d::UnitX()) * Eigen::AngleAxisd(c, Eigen::Vector3d::UnitY()) *
           Eigen::AngleAxisd(d, Eigen::Vector3d::UnitZ())).toRotationMatrix();
    }
    ASSERT_EQ(b->Attribute("quat"), nullptr) << "the test composes pos and euler only";
    Eigen::Isometry3d x = parent * Eigen::Translation3d(p) * Eigen::Quaterniond(r);
    for (auto* s = b->FirstChildElement("site"); s; s = s->NextSiblingElement("site")) {
      Eigen::Vector3d sp(0, 0, 0);
      if (const char* pos = s->Attribute("pos")) std::istringstream(pos) >> sp.x() >> sp.y() >> sp.z();
      out[s->Attribute("name")] = x * sp;
    }
    nested_sites(b, x, out);
  }
}

}  // namespace

TEST(SimRodent, EmbeddedAssetsAreTheShippedFiles) {
  EXPECT_EQ(std::string(rodent_xml()), read_file(RATBODY_SOURCE_DIR "/assets/dm_control_rodent/rodent.xml"));
  std::string skn = read_file(RATBODY_SOURCE_DIR "/assets/dm_control_rodent/rodent_walker_skin.skn");
  ASSERT_EQ(rodent_skin().size(), skn.size());
  EXPECT_TRUE(std::equal(rodent_skin().begin(), rodent_skin().end(), reinterpret_cast<const std::uint8_t*>(skn.data())));
}

TEST(SimRodent, ParsesBodiesJointsClassesAndRanges) {
  MjModel m = parse_mjcf(rodent_xml(), "rodent.xml");
  EXPECT_EQ(m.name, "rat");
  EXPECT_EQ(m.bodies.size(), 65u);
  EXPECT_EQ(m.joints.size(), 67u);  // the XML's 134 <joint> elements include 67 tendon references
  EXPECT_EQ(m.bodies[0].name, "torso");
  for (size_t i = 0; i < m.bodies.size(); ++i) EXPECT_LT(m.bodies[i].parent, static_cast<int>(i));
  // Range from a class two levels deep (lumbar > lumbar_extend), anchor from the parent class (lumbar).
  const MjJoint& v1 = m.joints[m.joint("vertebra_1_extend")];
  EXPECT_EQ(v1.cls, "lumbar_extend");
  EXPECT_TRUE(v1.limited);  // limited="true" comes from the top-level default
  EXPECT_DOUBLE_EQ(v1.range[0], -0.5235987755982988);
  EXPECT_DOUBLE_EQ(v1.range[1], 0.7853981633974483);
  EXPECT_NEAR((v1.pos - Eigen::Vector3d(0.003, 0, -0.003)).norm(), 0, 1e-15);
  // The joint's own range overrides its class's.
  EXPECT_DOUBLE_EQ(m.joints[m.joint("vertebra_C1_bend")].range[1], 0.2617993877991494);
  // Axis from the class (atlas: axis="0 -1 0"), normalised axes elsewhere.
  EXPECT_NEAR((m.joints[m.joint("atlas")].axis - Eigen::Vector3d(0, -1, 0)).norm(), 0, 1e-15);
  EXPECT_NEAR(m.joints[m.joint("knee_L")].axis.norm(), 1.0, 1e-12);
  EXPECT_DOUBLE_EQ(m.joints[m.joint("knee_L")].range[0], -1.221730476396031);
  EXPECT_DOUBLE_EQ(m.joints[m.joint("toe_R")].range[1], 0.8726646259971648);
  for (const auto& j : m.joints) {
    EXPECT_TRUE(j.limited) << j.name;
    EXPECT_LT(j.range[0], j.range[1]) << j.name;
  }
  EXPECT_GE(m.site("hip_L"), 0);
  EXPECT_EQ(m.bodies[m.sites[m.site("hip_L")].body].name, "pelvis");
}

TEST(SimRodent, MjcfDegreesChildclassAndErrors) {
  const char* xml = R"(<mujoco model="m">
  <default><joint range="-10 20"/>
    <default class="a"><joint axis="1 0 0"/><default class="b"><joint range="0 90"/></default></default>
  </default>
  <worldbody>
    <body name="r" childclass="b"><joint name="j1"/>
      <body name="c" pos="1 0 0" euler="0 0 90"><joint name="j2" class="a"/><site name="s" pos="1 0 0"/></body>
    </body>
  </worldbody></mujoco>)";
  MjModel m = parse_mjcf(xml, "t.xml");
  const MjJoint& j1 = m.joints[m.joint("j1")];
  EXPECT_EQ(j1.cls, "b");                      // from the body's childclass
  EXPECT_NEAR(j1.range[1], M_PI / 2, 1e-12);   // degrees by default
  EXPECT_NEAR(j1.axis.x(), 1.0, 1e-12);        // inherited from class a
  EXPECT_NEAR(m.joints[m.joint("j2")].range[0], -10 * M_PI / 180, 1e-12);
  Skeleton sk = skeleton_from_xml(m);
  Pose rest;
  rest.q.assign(2, 0.0);
  auto w = forward_kinematics(sk, rest);
  EXPECT_NEAR((site_position(sk, w, 0) - Eigen::Vector3d(1, 1, 0)).norm(), 0, 1e-12);  // turned 90 degrees about z
  // A hinge turns about its anchor.
  Pose bent = rest;
  bent.q[0] = M_PI / 2;  // j1 about x at the origin: the child's +y goes to +z
  w = forward_kinematics(sk, bent);
  EXPECT_NEAR((site_position(sk, w, 0) - Eigen::Vector3d(1, 0, 1)).norm(), 0, 1e-12);

  auto expect_error = [](const std::string& text, const std::string& needle) {
    try {
      parse_mjcf(text, "bad.xml");
      ADD_FAILURE() << "no error for " << needle;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  expect_error("<mujoco><worldbody>\n<body name=\"a\">\n<joint name=\"j\" class=\"nope\"/></body></worldbody></mujoco>",
               "bad.xml:3: unknown default class 'nope'");
  expect_error("<mujoco><worldbody>\n<body name=\"a\" pos=\"1 x 2\"/></worldbody></mujoco>", "bad.xml:2: attribute pos");
  expect_error("<mujoco><worldbody>\n<body name=\"a\"><joint name=\"j\" range=\"1\"/></body></worldbody></mujoco>",
               "bad.xml:2: attribute range needs 2 numbers");
  expect_error("<mujoco><worldbody><body name=\"a\">\n</worldbody></mujoco>", "bad.xml:");
  expect_error("<mujoco>\n<worldbody>\n<body name=\"a\"><joint name=\"j\" type=\"ball\"/></body></worldbody></mujoco>",
               "bad.xml:3: joint 'j': type 'ball' is not supported");
}

TEST(SimRodent, ForwardKinematicsAtRestPutsSitesWhereTheXmlNestingSays) {
  tinyxml2::XMLDocument doc;
  std::string xml(rodent_xml());
  ASSERT_EQ(doc.Parse(xml.data(), xml.size()), tinyxml2::XML_SUCCESS);
  std::map<std::string, Eigen::Vector3d> expected;
  nested_sites(doc.RootElement()->FirstChildElement("worldbody"), Eigen::Isometry3d::Identity(), expected);
  MjModel m = parse_mjcf(rodent_xml(), "rodent.xml");
  Skeleton sk = skeleton_from_xml(m);
  Pose rest;
  rest.q.assign(sk.joints.size(), 0.0);
  auto world = forward_kinematics(sk, rest);
  ASSERT_EQ(expected.size(), sk.sites.size());
  for (size_t s = 0; s < sk.sites.size(); ++s) {
    ASSERT_TRUE(expected.count(sk.sites[s].name)) << sk.sites[s].name;
    EXPECT_LT((site_position(sk, world, static_cast<int>(s)) - expected[sk.sites[s].name]).norm(), 1e-12) << sk.sites[s].name;
  }
}

TEST(SimRodent, SkinReadsAndWeldsToOneClosedSurface) {
  Skin s = read_skn(rodent_skin(), "skn");
  EXPECT_EQ(s.vertices.size(), 6880u);
  EXPECT_EQ(s.faces.size(), 10752u);
  EXPECT_EQ(s.bones.size(), 65u);
  WeldedSkin w = weld(s);
  EXPECT_EQ(w.vertices.size(), 5376u);
  EXPECT_EQ(w.faces.size(), 10752u);
  // Closed: every undirected edge is shared by two faces, except the 4 non-manifold ones the README names.
  std::map<std::pair<int, int>, int> edges;
  for (const auto& f : w.faces)
    for (int k = 0; k < 3; ++k) ++edges[std::minmax(f[k], f[(k + 1) % 3])];
  int not_two = 0;
  for (const auto& [e, n] : edges) not_two += n != 2;
  EXPECT_LE(not_two, 4);
  for (const auto& ws : w.weights) {
    double sum = 0;
    for (const auto& [b, x] : ws) sum += x;
    EXPECT_NEAR(sum, 1.0, 1e-9);
  }
}

TEST(SimRodent, SkinReaderRejectsMalformedFiles) {
  auto bytes = std::vector<std::uint8_t>(rodent_skin().begin(), rodent_skin().end());
  auto expect_error = [](std::vector<std::uint8_t> b, const std::string& needle) {
    try {
      read_skn(b, "bad.skn");
      ADD_FAILURE() << "no error for " << needle;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  expect_error(std::vector<std::uint8_t>(bytes.begin(), bytes.begin() + 1000), "bad.skn: byte ");
  auto extra = bytes;
  extra.push_back(0);
  expect_error(extra, "1 bytes after the last bone");
  auto badface = bytes;
  std::int32_t big = 99999;
  std::memcpy(badface.data() + 16 + 4 * 3 * 6880 + 4 * 2 * 6880, &big, 4);  // first face index
  expect_error(badface, "face vertex 99999 out of range");
}

TEST(SimRodent, SkinSkeletonAtRestReproducesTheSkinExactly) {
  const Rig& r = rodent_rig();
  Pose rest;
  rest.q.assign(r.skeleton.joints.size(), 0.0);
  auto world = forward_kinematics(r.skeleton, rest);
  auto v = skin_vertices(r.skin, r.bone_body, world);
  double worst = 0;
  for (size_t i = 0; i < v.size(); ++i) worst = std::max(worst, (v[i] - r.skin.vertices[i]).norm());
  EXPECT_LT(worst, 1e-9);  // metres: the skeleton at rest is the bind pose
  // The skin was bound to a skeleton ~1.2x the XML's: scaled XML body positions land near the bind positions.
  EXPECT_GT(r.fitted_scale, 1.15);
  EXPECT_LT(r.fitted_scale, 1.30);
  MjModel m = parse_mjcf(rodent_xml(), "rodent.xml");
  auto xml_world = forward_kinematics(skeleton_from_xml(m, r.fitted_scale), rest);
  Eigen::Vector3d offset = world[0].translation() - xml_world[0].translation();
  std::vector<double> err;
  for (size_t b = 0; b < world.size(); ++b) err.push_back((world[b].translation() - xml_world[b].translation() - offset).norm());
  std::sort(err.begin(), err.end());
  EXPECT_LT(err[err.size() / 2], 0.006);  // median under 6 mm (unscaled it would be ~18 mm)
  // Bind orientations are the XML's rest orientations.
  for (size_t b = 0; b < world.size(); ++b)
    EXPECT_LT((world[b].linear() - xml_world[b].linear()).norm(), 1e-6) << r.skeleton.bodies[b].name;
}

TEST(SimRodent, IndividualsGrowWithAgeAndCarryThePapersMarkers) {
  double prev = 0;
  for (int age : {5, 7, 9, 11, 14}) {
    Individual ind = make_individual(age, paper_marker_count(age), 100 + age);
    Pose rest;
    rest.q.assign(ind.rig.skeleton.joints.size(), 0.0);
    Surface s = pose_surface(ind, rest, 0.0);
    const auto& k = keypoint_vertices();
    double len = (s.vertices[k[0]] - s.vertices[k[9]]).norm();
    EXPECT_NEAR(len, ind.length_mm, 0.03 * ind.length_mm) << age;
    EXPECT_GT(len, prev);
    prev = len;
    EXPECT_EQ(static_cast<int>(ind.markers.size()), paper_marker_count(age));
    std::set<std::string> ids;
    for (const auto& mk : ind.markers) {
      EXPECT_TRUE(ids.insert(mk.id).second) << mk.id;
      EXPECT_TRUE(mk.colour == "red" || mk.colour == "black" || mk.colour == "orange" || mk.colour == "blue");
    }
  }
  EXPECT_NEAR(nose_to_tail_base_mm(5), 140, 1e-9);
  EXPECT_NEAR(nose_to_tail_base_mm(14), 240, 1e-9);
  EXPECT_EQ(paper_marker_count(7), 58);
  EXPECT_EQ(paper_marker_count(9), 33);
  EXPECT_EQ(paper_marker_count(11), 66);
}

TEST(SimRodent, KeypointsSitAtAnatomicalPlaces) {
  Individual ind = make_individual(11, 0, 1);
  Pose rest;
  rest.q.assign(ind.rig.skeleton.joints.size(), 0.0);
  Surface s = pose_surface(ind, rest, 0.0);
  std::map<std::string, Eigen::Vector3d> k;
  for (size_t i = 0; i < keypoint_names().size(); ++i) k[keypoint_names()[i]] = s.vertices[keypoint_vertices()[i]];
  // +x forward, +y left, +z up.
  EXPECT_GT(k["nose"].x(), k["eye_left"].x());
  EXPECT_GT(k["eye_left"].x(), k["ear_left"].x());
  EXPECT_GT(k["ear_left"].x(), k["tail_base"].x());
  EXPECT_GT(k["eye_left"].y(), 0);
  EXPECT_LT(k["eye_right"].y(), 0);
  EXPECT_GT(k["ear_left"].y(), 0);
  EXPECT_LT(k["ear_right"].y(), 0);
  EXPECT_NEAR(k["eye_left"].y(), -k["eye_right"].y(), 1.0);  // the model is symmetric
  EXPECT_GT(k["ear_left"].z(), k["eye_left"].z());
  EXPECT_GT(k["paw_front_left"].x(), k["paw_back_left"].x());
  for (const char* paw : {"paw_front_left", "paw_front_right", "paw_back_left", "paw_back_right"})
    EXPECT_LT(k[paw].z(), 12.0) << paw;  // on the floor at rest
  EXPECT_GT(k["paw_front_left"].y(), 0);
  EXPECT_LT(k["paw_back_right"].y(), 0);
}

TEST(SimRodent, MarkersKeepTheirBarycentricPlaceAcrossPoses) {
  Individual ind = make_individual(7, 58, 7);
  Pose a, b;
  a.q.assign(ind.rig.skeleton.joints.size(), 0.0);
  b = a;
  for (size_t j = 0; j < b.q.size(); ++j) {
    const auto& jt = ind.rig.skeleton.joints[j];
    b.q[j] = jt.lo + 0.7 * (jt.hi - jt.lo);
  }
  b.root = Eigen::Translation3d(10, -20, 5) * Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ());
  Surface sa = pose_surface(ind, a, 0.0), sb = pose_surface(ind, b, 0.3);
  const auto& faces = ind.rig.skin.faces;
  double moved = 0;
  for (const auto& m : ind.markers) {
    Eigen::Vector3d pb = marker_position(ind, m, sb.vertices);
    const auto& t = faces[m.face];
    // Recover the barycentric coordinates of the posed marker in its posed face: they are the same.
    Eigen::Matrix<double, 3, 2> E;
    E << sb.vertices[t[1]] - sb.vertices[t[0]], sb.vertices[t[2]] - sb.vertices[t[0]];
    Eigen::Vector2d uv = E.colPivHouseholderQr().solve(pb - sb.vertices[t[0]]);
    EXPECT_NEAR(uv[0], m.bary[1], 1e-9);
    EXPECT_NEAR(uv[1], m.bary[2], 1e-9);
    moved = std::max(moved, (pb - marker_position(ind, m, sa.vertices)).norm());
  }
  EXPECT_GT(moved, 10.0);  // the pose did move them
}

TEST(SimRodent, GirthBulgesWhenTheSpineFlexesAndBreathingMovesTheThorax) {
  Individual ind = make_individual(11, 0, 3);
  const Skeleton& sk = ind.rig.skeleton;
  Pose rest;
  rest.q.assign(sk.joints.size(), 0.0);
  Pose flexed = rest, stretched = rest;
  for (const char* j : {"vertebra_1_extend", "vertebra_4_extend"}) {
    flexed.q[sk.joint(j)] = sk.joints[sk.joint(j)].hi;  // positive "extend" rounds the back in this model
    stretched.q[sk.joint(j)] = sk.joints[sk.joint(j)].lo;
  }
  // Half-width of the trunk at the lumbar spine, compared with plain skinning of the same pose.
  auto girth_gain = [&](const Pose& p) {
    Surface s = pose_surface(ind, p, 0.0);
    auto lbs = skin_vertices(ind.rig.skin, ind.rig.bone_body, s.bodies);
    Eigen::Vector3d c = s.bodies[ind.rig.body("vertebra_4")].translation();
    double a = 0, b = 0;
    for (size_t v = 0; v < lbs.size(); ++v)
      if (ind.shape.spine_of_vertex[v] == 3 && ind.shape.trunk_weight[v] > 0.9) a += (s.vertices[v] - c).norm(), b += (lbs[v] - c).norm();
    return a / b;
  };
  double g_rest = girth_gain(rest), g_flex = girth_gain(flexed), g_stretch = girth_gain(stretched);
  EXPECT_GT(g_flex, g_rest + 0.01);
  EXPECT_LT(g_stretch, g_rest - 0.01);
  // Breathing: the thorax moves over a breath; the tail tip does not.
  double moved_thorax = 0, moved_tail = 0;
  Surface s0 = pose_surface(ind, rest, 0.0);
  Surface s1 = pose_surface(ind, rest, 0.25 / ind.shape.breath_hz);
  for (size_t v = 0; v < s0.vertices.size(); ++v) {
    double d = (s0.vertices[v] - s1.vertices[v]).norm();
    if (ind.shape.breath_weight[v] > 0.8) moved_thorax = std::max(moved_thorax, d);
    if (ind.shape.trunk_weight[v] == 0 && s0.vertices[v].x() < -150) moved_tail = std::max(moved_tail, d);
  }
  EXPECT_GT(moved_thorax, 0.3);
  EXPECT_LT(moved_tail, 1.2);  // fur only
}

TEST(SimRodent, MarkersAreDorsalLateralAndSomeVentral) {
  Individual ind = make_individual(11, 66, 21);
  Pose rest;
  rest.q.assign(ind.rig.skeleton.joints.size(), 0.0);
  Surface s = pose_surface(ind, rest, 0.0);
  std::map<char, int> count;
  double min_gap = 1e9;
  for (size_t i = 0; i < ind.markers.size(); ++i) {
    const Marker& m = ind.markers[i];
    Eigen::Vector3d n = marker_normal(m, ind, ind.rig.skin.vertices);
    ++count[m.id[0]];
    if (m.id[0] == 'd') EXPECT_GT(n.z(), 0.5) << m.id;
    if (m.id[0] == 'l') EXPECT_GT(std::abs(n.y()), 0.5) << m.id;
    if (m.id[0] == 'v') EXPECT_LT(n.z(), -0.5) << m.id;
    for (size_t k = 0; k < i; ++k)
      min_gap = std::min(min_gap, (marker_position(ind, m, s.vertices) - marker_position(ind, ind.markers[k], s.vertices)).norm());
  }
  EXPECT_EQ(count['d'] + count['l'] + count['v'], 66);
  EXPECT_GT(count['d'], count['l']);
  EXPECT_GT(count['l'], count['v']);
  EXPECT_GT(count['v'], 0);
  EXPECT_GT(min_gap, 5.5);  // beads (5.5 mm) do not overlap
  // Another seed, another bead set.
  Individual other = make_individual(11, 66, 22);
  int same = 0;
  for (size_t i = 0; i < 66; ++i) same += other.markers[i].face == ind.markers[i].face;
  EXPECT_LT(same, 10);
}

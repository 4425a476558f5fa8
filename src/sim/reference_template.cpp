#include "ratbody/sim/reference_template.hpp"

#include <filesystem>
#include <ostream>
#include <stdexcept>

#include "ratbody/geom/mesh.hpp"
#include "ratbody/geom/mesh_io.hpp"
#include "ratbody/atomic_file.hpp"
#include "sim/behaviour.hpp"
#include "sim/individual.hpp"

namespace ratbody::sim {
namespace {

// A 9-week rat (the middle of the ages the paper trains on; the similarity rescales it anyway) with a fixed
// seed, so every dataset without canonical.ply gets the same template.
constexpr int kTemplateAgeWeeks = 9;
constexpr std::uint64_t kTemplateSeed = 20241213;
// Long enough for the first full rear (the schedule walks for at most 3.3 s, then rears).
constexpr int kTemplateFrames = 360;

}  // namespace

void write_reference_template(const std::string& dir) {
  const Individual ind = make_individual(kTemplateAgeWeeks, 0, kTemplateSeed);
  SequenceOptions so;
  so.frames = kTemplateFrames;
  so.seed = kTemplateSeed;
  const Sequence seq = make_sequence(ind, so);
  // The simulator falls back to frame 0 (walking) when a session holds no full rear: not a reference pose.
  if (seq.reference_frame <= 0) throw std::logic_error("template: the template's behaviour sequence holds no full rear");
  const auto& fr = seq.frames[static_cast<size_t>(seq.reference_frame)];
  const Surface s = pose_surface(ind, fr.pose, fr.t);
  geom::Mesh m;
  const auto& faces = ind.rig.skin.faces;
  m.V.resize(static_cast<Eigen::Index>(s.vertices.size()), 3);
  m.F.resize(static_cast<Eigen::Index>(faces.size()), 3);
  for (size_t i = 0; i < s.vertices.size(); ++i) m.V.row(static_cast<Eigen::Index>(i)) = s.vertices[i].transpose();
  for (size_t f = 0; f < faces.size(); ++f)
    for (int k = 0; k < 3; ++k) m.F(static_cast<Eigen::Index>(f), k) = faces[f][k];

  std::filesystem::create_directories(dir);
  geom::write_ply(dir + "/rat_reference_pose.ply", m);
  write_file_atomically(dir + "/rat_reference_keypoints.csv", [&](std::ostream& os) {
    os << "keypoint,vertex\n";
    const auto& names = keypoint_names();
    const auto& verts = keypoint_vertices();
    for (size_t k = 0; k < names.size(); ++k) os << names[k] << ',' << verts[k] << '\n';
  });
}

}  // namespace ratbody::sim

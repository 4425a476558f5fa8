#include "ratbody/model/template_canonical.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <sstream>
#include <stdexcept>

#include "ratbody/error.hpp"
#include "ratbody/geom/align_to_canonical.hpp"
#include "ratbody/geom/mesh_io.hpp"

namespace ratbody::model {
namespace embedded {
extern const std::uint8_t template_ply[];
extern const std::size_t template_ply_size;
extern const std::uint8_t template_keypoints[];
extern const std::size_t template_keypoints_size;
}  // namespace embedded
namespace {

std::string embedded_text(const std::uint8_t* bytes, std::size_t n) { return {reinterpret_cast<const char*>(bytes), n}; }

// The shipped template (assets/template/, embedded at build time; remade by `ratbody simulate --template`):
// the mesh, and the keypoints as its vertices, each made a surface point at a corner of a face that holds it.
RatTemplate make_template() {
  RatTemplate t;
  std::istringstream ply(embedded_text(embedded::template_ply, embedded::template_ply_size));
  t.surface = geom::read_ply(ply, "assets/template/rat_reference_pose.ply");
  std::istringstream csv(embedded_text(embedded::template_keypoints, embedded::template_keypoints_size));
  std::string line;
  std::getline(csv, line);  // keypoint,vertex
  while (std::getline(csv, line)) {
    const auto comma = line.find(',');
    if (comma == std::string::npos) throw std::logic_error("template: bad row in rat_reference_keypoints.csv: " + line);
    const int v = std::stoi(line.substr(comma + 1));
    geom::SurfacePoint p{-1, Eigen::Vector3d::Zero()};
    for (Eigen::Index f = 0; f < t.surface.F.rows() && p.face < 0; ++f)
      for (int k = 0; k < 3; ++k)
        if (t.surface.F(f, k) == v) p.face = static_cast<int>(f), p.bary(k) = 1;
    if (p.face < 0) throw std::logic_error("template: keypoint vertex " + std::to_string(v) + " is in no face");
    t.keypoint_names.push_back(line.substr(0, comma));
    t.keypoints.push_back(p);
  }
  return t;
}

// The inverse of x ↦ s R x + t, applied to rows.
Eigen::MatrixXd apply_inverse(const geom::Similarity& sim, const Eigen::MatrixXd& X) {
  return ((X.rowwise() - sim.translation.transpose()) * sim.rotation) / sim.scale;
}

}  // namespace

const RatTemplate& rat_template() {
  static const RatTemplate t = make_template();
  return t;
}

namespace {

std::string joined(const std::vector<std::string>& names) {
  std::string s;
  for (const auto& n : names) s += (s.empty() ? "" : ", ") + n;
  return s.empty() ? "none" : s;
}

}  // namespace

TemplateCanonical fit_template(const RatTemplate& t, const std::vector<std::string>& names, const Eigen::MatrixXd& keypoints,
                               const Eigen::MatrixXd& markers, const TemplateCanonicalOptions& o) {
  return fit_template(t, names, keypoints, std::vector<bool>(names.size(), true), markers, o);
}

TemplateCanonical fit_template(const RatTemplate& t, const std::vector<std::string>& names, const Eigen::MatrixXd& keypoints,
                               const std::vector<bool>& observed, const Eigen::MatrixXd& markers, const TemplateCanonicalOptions& o) {
  if (observed.size() != names.size() || keypoints.rows() != static_cast<Eigen::Index>(names.size()))
    throw std::invalid_argument("fit_template: names, keypoints and observed flags differ in length");
  // The frame's observed keypoints that the template has, by name; the others get their p̃ from closest points
  // later (build_canonical). A keypoint the frame lacks (a skeleton without eyes) is simply not a constraint.
  geom::CanonicalSurface cs{t.surface, {}};
  std::vector<Eigen::Index> rows;
  std::vector<std::string> known, unknown;
  for (size_t i = 0; i < names.size(); ++i) {
    if (!observed[i]) continue;
    const auto it = std::find(t.keypoint_names.begin(), t.keypoint_names.end(), names[i]);
    if (it == t.keypoint_names.end()) {
      unknown.push_back(names[i]);
      continue;
    }
    known.push_back(names[i]);
    cs.keypoints.push_back(t.keypoints[static_cast<size_t>(it - t.keypoint_names.begin())]);
    rows.push_back(static_cast<Eigen::Index>(i));
  }
  if (rows.size() < 3)
    throw InputError("dataset.json: keypoints: the rat template needs 3 of its keypoints (" + joined(t.keypoint_names) +
                     ") in the frame it is fitted to, and finds " + std::to_string(rows.size()) + " (found: " + joined(known) +
                     (unknown.empty() ? "" : "; observed but not the template's: " + joined(unknown)) +
                     "); give the dataset a canonical.ply");
  Eigen::MatrixXd P(static_cast<Eigen::Index>(rows.size()), 3);
  for (size_t k = 0; k < rows.size(); ++k) P.row(static_cast<Eigen::Index>(k)) = keypoints.row(rows[k]);

  // Why fit rather than relax build_canonical: build_canonical takes p̃ as the closest points of S̃ to the
  // reference keypoints and requires them to lie on it. A template only scaled onto the data has them several
  // mm off (other pose, other rat), and the closest point of a paw or an ear can then be a place on the chest
  // or the head beside it. With the keypoints hard, p̃ are the template's own anatomical points, exactly on
  // S̃, and the requirement holds as it does for a canonical.ply.
  // align_to_canonical brings the rat into the template's frame and deforms the template there; ARAP is
  // equivariant under similarities (both energy terms scale by s²), so mapping the deformed template back
  // is the same as deforming a template scaled and placed on the data.
  geom::AlignmentOptions ao;
  ao.outer_iterations = o.rounds;
  ao.arap_iterations = o.arap_iterations;
  const Eigen::MatrixXd B = o.use_markers ? markers : Eigen::MatrixXd(0, 3);
  const geom::Alignment a = geom::align_to_canonical(cs, P, B, ao);

  TemplateCanonical out;
  out.surface = {apply_inverse(a.similarity, a.deformed), t.surface.F};
  out.keypoints_used = static_cast<int>(rows.size());
  out.markers_used = static_cast<int>(B.rows());
  out.scale = 1.0 / a.similarity.scale;
  const Eigen::MatrixXd mapped = a.similarity.apply(P);
  for (size_t k = 0; k < rows.size(); ++k)
    out.similarity_residual_mm +=
        (geom::surface_point_position(t.surface.V, t.surface.F, cs.keypoints[k]) - mapped.row(static_cast<Eigen::Index>(k)).transpose()).norm() *
        out.scale / static_cast<double>(rows.size());
  return out;
}

TemplateCanonical template_canonical(const data::Dataset& d, const std::vector<Frame>& frames, const std::vector<std::string>& rats,
                                     const TemplateCanonicalOptions& o) {
  // The training rats first (their reference frame is then S̃ itself, as with a canonical.ply of one of them).
  std::vector<const data::IndividualRow*> order;
  for (const auto& name : rats)
    for (const auto& r : d.individuals)
      if (r.individual == name) order.push_back(&r);
  for (const auto& r : d.individuals)
    if (std::find(order.begin(), order.end(), &r) == order.end()) order.push_back(&r);
  auto reference = [&](const data::IndividualRow* r) -> const Frame* {
    const auto f = std::find_if(frames.begin(), frames.end(), [&](const Frame& x) {
      return x.session == r->reference_session && x.individual == r->individual && x.frame == r->reference_frame;
    });
    return f == frames.end() ? nullptr : &*f;
  };
  // The template's keypoints that a frame observes (the fit needs 3 of them).
  auto template_keypoints = [&](const Frame& f) {
    std::vector<std::string> found;
    for (size_t i = 0; i < f.observed.size(); ++i)
      if (f.observed[i] && std::count(rat_template().keypoint_names.begin(), rat_template().keypoint_names.end(), d.keypoint_names[i]))
        found.push_back(d.keypoint_names[i]);
    return found;
  };
  // A reference frame with every keypoint first (build_canonical places p̃ from it alone); else one with at
  // least 3 of the template's keypoints: the fit uses those, and build_canonical places the others.
  for (const bool complete : {true, false})
    for (const data::IndividualRow* r : order) {
      const Frame* f = reference(r);
      if (!f || (complete ? f->observed_count() != static_cast<int>(f->observed.size()) : template_keypoints(*f).size() < 3)) continue;
      // Every bead triangulated in that frame, labelled or not: a closest-point target needs no identity.
      std::vector<Eigen::RowVector3d> beads;
      for (const auto& m : d.markers)
        if (m.session == f->session && m.frame == f->frame && m.individual == f->individual) beads.emplace_back(m.x, m.y, m.z);
      Eigen::MatrixXd B(static_cast<Eigen::Index>(beads.size()), 3);
      for (size_t j = 0; j < beads.size(); ++j) B.row(static_cast<Eigen::Index>(j)) = beads[j];
      TemplateCanonical out = fit_template(rat_template(), d.keypoint_names, f->keypoints, f->observed, B, o);
      out.individual = r->individual;
      out.session = r->reference_session;
      out.frame = r->reference_frame;
      return out;
    }
  std::string seen;
  for (size_t i = 0; i < order.size() && i < 4; ++i) {
    const Frame* f = reference(order[i]);
    seen += (i ? "; " : "") + order[i]->individual + " " + order[i]->reference_session + " frame " +
            std::to_string(order[i]->reference_frame) + ": " + (f ? joined(template_keypoints(*f)) : "not in keypoints.csv");
  }
  throw InputError("individuals.csv: reference_frame: no individual's reference frame has 3 of the rat template's keypoints (" +
                   joined(rat_template().keypoint_names) + ") in keypoints.csv; found: " + seen + (order.size() > 4 ? "; ..." : "") +
                   ". Without canonical.ply the template is placed on such a frame");
}

}  // namespace ratbody::model

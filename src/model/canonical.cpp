#include "ratbody/model/canonical.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <stdexcept>

#include "ratbody/error.hpp"
#include "ratbody/geom/align_to_canonical.hpp"
#include "ratbody/geom/closest_point.hpp"
#include "ratbody/geom/laplace_beltrami.hpp"
#include "ratbody/geom/umeyama.hpp"

namespace ratbody::model {
namespace {

// Mean distance between all pairs of observed keypoints (a size that does not depend on the pose much).
double keypoint_spread(const Eigen::MatrixXd& P, const std::vector<bool>& obs) {
  double sum = 0;
  int n = 0;
  for (Eigen::Index i = 0; i < P.rows(); ++i)
    for (Eigen::Index j = i + 1; j < P.rows(); ++j)
      if (obs[i] && obs[j]) sum += (P.row(i) - P.row(j)).norm(), ++n;
  return n ? sum / n : 0;
}

const Frame* find_frame(const std::vector<Frame>& frames, const std::string& session, const std::string& individual,
                        int frame, bool need_markers) {
  const Frame* best = nullptr;
  for (const auto& f : frames) {
    if (f.session != session || f.individual != individual) continue;
    if (need_markers && f.markers.empty()) continue;
    if (f.observed_count() != static_cast<int>(f.observed.size())) continue;
    if (!best || std::abs(f.frame - frame) < std::abs(best->frame - frame)) best = &f;
  }
  return best;
}

// The labelled frame near `frame` whose markers place the rat on S̃: the nearest with every keypoint (as the
// reference frame needs), else, where no such frame is within `window` frames (a skeleton that shows some
// keypoint only now and then), the nearest with at least 3 keypoints.
const Frame* find_marker_frame(const std::vector<Frame>& frames, const std::string& session, const std::string& individual,
                               int frame, int window) {
  const Frame* f = find_frame(frames, session, individual, frame, true);
  if (f && std::abs(f->frame - frame) <= window) return f;
  const Frame* best = nullptr;
  for (const auto& g : frames) {
    if (g.session != session || g.individual != individual || g.markers.empty() || g.observed_count() < 3) continue;
    if (!best || std::abs(g.frame - frame) < std::abs(best->frame - frame)) best = &g;
  }
  return best && std::abs(best->frame - frame) <= window ? best : f;
}

// align_to_canonical with the keypoints the frame observes (all of them in a complete frame).
geom::Alignment align_observed(const geom::CanonicalSurface& cs, const Frame& g, const Eigen::MatrixXd& markers,
                               const geom::AlignmentOptions& ao) {
  if (g.observed_count() == static_cast<int>(g.observed.size())) return geom::align_to_canonical(cs, g.keypoints, markers, ao);
  geom::CanonicalSurface sub{cs.mesh, {}};
  Eigen::MatrixXd P(g.observed_count(), 3);
  for (size_t i = 0, r = 0; i < g.observed.size(); ++i)
    if (g.observed[i]) sub.keypoints.push_back(cs.keypoints[i]), P.row(static_cast<Eigen::Index>(r++)) = g.keypoints.row(static_cast<Eigen::Index>(i));
  return geom::align_to_canonical(sub, P, markers, ao);
}

// p̃ of a keypoint that the reference frame `ref` lacks: from the nearest frame of the same rat (its session
// first) that observes it and shares 3 keypoints with `ref`, brought onto S̃ by the similarity of the shared
// keypoints (their places `placed`, mm), then the closest point of S̃. nullopt when no frame has it.
std::optional<geom::SurfacePoint> place_from_other_frame(const std::vector<Frame>& frames, const Frame& ref, int k,
                                                          const Eigen::MatrixXd& placed, const geom::ClosestPointTree& tree) {
  const Frame* best = nullptr;
  auto shared = [&](const Frame& g) {
    int n = 0;
    for (size_t i = 0; i < g.observed.size(); ++i) n += g.observed[i] && ref.observed[i];
    return n;
  };
  auto closer = [&](const Frame& a, const Frame& b) {
    const bool sa = a.session == ref.session, sb = b.session == ref.session;
    if (sa != sb) return sa;
    return std::abs(a.frame - ref.frame) < std::abs(b.frame - ref.frame);
  };
  for (const auto& g : frames)
    if (g.individual == ref.individual && g.observed[k] && shared(g) >= 3 && (!best || closer(g, *best))) best = &g;
  if (!best) return std::nullopt;
  const int n = shared(*best);
  Eigen::MatrixXd src(n, 3), dst(n, 3);
  for (size_t i = 0, r = 0; i < ref.observed.size(); ++i)
    if (best->observed[i] && ref.observed[i]) {
      src.row(static_cast<Eigen::Index>(r)) = best->keypoints.row(static_cast<Eigen::Index>(i));
      dst.row(static_cast<Eigen::Index>(r++)) = placed.row(static_cast<Eigen::Index>(i));
    }
  const geom::Similarity sim = geom::umeyama_similarity(src, dst);
  const Eigen::MatrixXd at = sim.apply(best->keypoints.row(k));
  return tree.query(Eigen::Vector3d(at.row(0).transpose())).where;
}

}  // namespace

RatParams RatParams::uniform(const std::string& individual, int K, int N, double scale) {
  RatParams p;
  p.individual = individual;
  p.c_p = Eigen::VectorXd::Constant(K, scale);
  p.t_p = Eigen::MatrixXd::Zero(K, 3);
  p.c_b = Eigen::VectorXd::Constant(N, scale);
  p.t_b = Eigen::MatrixXd::Zero(N, 3);
  return p;
}

int CanonicalModel::rat_index(const std::string& individual) const {
  for (size_t i = 0; i < rats.size(); ++i)
    if (rats[i].individual == individual) return static_cast<int>(i);
  return -1;
}

double CanonicalModel::keypoint_length_ratio(const std::string& individual, const Frame& f) const {
  // The size is read off the head (nose, eyes, ears) where a frame has two of them: the skull is rigid, so its
  // keypoints' distances do not change with the pose. The whole set's spread shrinks when a rat curls or crouches
  // (on the paper preset it reads 4-6 % below the C fitted to the training rats' markers; the head, 0-2 %).
  // Frames with fewer head keypoints fall back to the spread of all observed keypoints.
  if (f.individual != individual || f.observed_count() < 3) return std::numeric_limits<double>::quiet_NaN();
  std::vector<bool> head(K(), false);
  int heads = 0;
  for (int i : roles.head)
    if (f.observed[i]) head[i] = true, ++heads;
  // Compare like with like: the spread of the same subset of keypoints.
  const std::vector<bool>& subset = heads >= 2 ? head : f.observed;
  const double a = keypoint_spread(f.keypoints, subset), b = keypoint_spread(p_tilde * unit_mm, subset);
  return a > 0 && b > 0 ? a / b : std::numeric_limits<double>::quiet_NaN();
}

double CanonicalModel::keypoint_length_size(const std::string& individual, std::vector<double> ratios) const {
  ratios.erase(std::remove_if(ratios.begin(), ratios.end(), [](double r) { return std::isnan(r); }), ratios.end());
  if (ratios.empty())
    throw InputError("model: no frame of " + individual + " with three observed keypoints to measure its size");
  std::nth_element(ratios.begin(), ratios.begin() + ratios.size() / 2, ratios.end());
  return ratios[ratios.size() / 2];
}

RatParams CanonicalModel::keypoint_length_params(const std::string& individual, const std::vector<Frame>& frames) const {
  std::vector<double> ratios;
  for (const auto& f : frames) ratios.push_back(keypoint_length_ratio(individual, f));
  return RatParams::uniform(individual, K(), N(), keypoint_length_size(individual, std::move(ratios)));
}

RatParams CanonicalModel::new_rat_params(const std::string& individual, const std::vector<Frame>& frames,
                                         const std::vector<RatParams>& met) const {
  return new_rat_params(individual, keypoint_length_params(individual, frames).c_b(0), met);
}

RatParams CanonicalModel::new_rat_params(const std::string& individual, double size,
                                         const std::vector<RatParams>& met) const {
  if (!(size > 0 && std::isfinite(size)))
    throw std::invalid_argument("model: rat " + individual + "'s size must be positive and finite");
  RatParams p = RatParams::uniform(individual, K(), N(), size);
  p.size = size;
  if (met.empty()) return p;
  const double R = double(met.size());
  bool sized = true;
  Eigen::VectorXd c_p = Eigen::VectorXd::Zero(K()), c_b = Eigen::VectorXd::Zero(N());
  for (const auto& r : met) {
    if (r.c_p.size() != K() || r.t_p.rows() != K() || r.c_b.size() != N() || r.t_b.rows() != N())
      throw std::invalid_argument("model: rat " + r.individual + "'s C, T do not match the model's keypoints and points");
    p.t_p += r.t_p / R, p.t_b += r.t_b / R;
    if (!(r.size > 0)) sized = false;
    else c_p += r.c_p / (r.size * R), c_b += r.c_b / (r.size * R);
  }
  if (sized) p.c_p = p.size * c_p, p.c_b = p.size * c_b;
  // Float, as every parameter a checkpoint holds.
  for (auto* x : {&p.c_p, &p.c_b}) *x = x->cast<float>().cast<double>();
  for (auto* x : {&p.t_p, &p.t_b}) *x = x->cast<float>().cast<double>();
  return p;
}

std::vector<bool> CanonicalModel::points_of(const std::string& individual) const {
  std::vector<bool> m(N());
  const std::string prefix = individual + "/";
  for (int j = 0; j < N(); ++j) m[j] = point_names[j].rfind(prefix, 0) == 0;
  return m;
}

void CanonicalModel::derive() {
  const auto lb = geom::laplace_beltrami_basis(surface, encoding.eigenfunctions + 1);
  features_p = positional_features(lb.eigenvectors, surface.F, keypoint_places, encoding);
  features_b = positional_features(lb.eigenvectors, surface.F, point_places, encoding);
  coords_p = positional_coordinates(lb.eigenvectors, surface.F, keypoint_places, encoding);
  coords_b = positional_coordinates(lb.eigenvectors, surface.F, point_places, encoding);
  p_tilde.resize(K(), 3);
  b_tilde.resize(N(), 3);
  for (int i = 0; i < K(); ++i) p_tilde.row(i) = geom::surface_point_position(surface.V, surface.F, keypoint_places[i]).transpose();
  for (int j = 0; j < N(); ++j) b_tilde.row(j) = geom::surface_point_position(surface.V, surface.F, point_places[j]).transpose();
  consistency = PositionConsistency::build(b_tilde);
  roles = heading_roles(keypoint_names);
}

CanonicalModel build_canonical(const data::Dataset& d, const std::vector<Frame>& frames, const geom::Mesh& mesh_mm,
                               const std::vector<std::string>& rats, const CanonicalOptions& options) {
  geom::validate_mesh(mesh_mm, "canonical surface");
  CanonicalModel m;
  m.keypoint_names = d.keypoint_names;
  m.encoding = options.encoding;
  m.roles = heading_roles(d.keypoint_names);
  const int K = m.K();
  const geom::ClosestPointTree tree(mesh_mm);

  // p̃: the closest points of S̃ to the reference keypoints of the rat whose reference frame S̃ is. A reference
  // frame with every keypoint is taken first; where none has them all (a keypoint the skeleton shows only now
  // and then), one with at least 3, and each keypoint it lacks is placed from another frame of that rat.
  double best = std::numeric_limits<double>::infinity();
  const Frame* best_frame = nullptr;
  for (const bool complete : {true, false}) {
    for (const auto& ind : d.individuals) {
      const Frame* f = complete ? find_frame(frames, ind.reference_session, ind.individual, ind.reference_frame, false) : nullptr;
      if (!complete)
        for (const auto& g : frames)
          if (g.session == ind.reference_session && g.individual == ind.individual && g.frame == ind.reference_frame &&
              g.observed_count() >= 3)
            f = &g;
      if (!f || f->frame != ind.reference_frame) continue;
      const auto cps = tree.query(f->keypoints);
      double mean = 0;
      for (int i = 0; i < K; ++i) mean += f->observed[i] ? cps[i].distance / f->observed_count() : 0;
      if (mean < best) {
        best = mean, best_frame = f;
        m.keypoint_places.clear();
        for (const auto& c : cps) m.keypoint_places.push_back(c.where);
      }
    }
    if (best_frame) break;
  }
  const double diag = geom::bounding_box_diagonal(mesh_mm.V);
  if (!(best < 0.05 * diag))
    throw InputError("canonical.ply: no individual's reference-frame keypoints lie on it (nearest mean distance " +
                     std::to_string(best) + " mm); it must be a rat's surface in its reference frame, in world mm");
  if (best_frame->observed_count() < K) {
    Eigen::MatrixXd placed(K, 3);
    for (int i = 0; i < K; ++i) placed.row(i) = geom::surface_point_position(mesh_mm.V, mesh_mm.F, m.keypoint_places[i]).transpose();
    for (int i = 0; i < K; ++i) {
      if (best_frame->observed[i]) continue;
      const auto p = place_from_other_frame(frames, *best_frame, i, placed, tree);
      if (!p)
        throw InputError("keypoints.csv: " + d.keypoint_names[i] + " is missing from " + best_frame->individual +
                         "'s reference frame (" + best_frame->session + " frame " + std::to_string(best_frame->frame) +
                         ") and from every other frame of that rat that shares 3 keypoints with it");
      m.keypoint_places[i] = *p;
    }
  }

  Eigen::MatrixXd p_mm(K, 3);
  for (int i = 0; i < K; ++i) p_mm.row(i) = geom::surface_point_position(mesh_mm.V, mesh_mm.F, m.keypoint_places[i]).transpose();

  // b̃ and C of every marker-bearing rat: the alignment runs in S̃'s own (mm) frame.
  geom::CanonicalSurface cs{mesh_mm, m.keypoint_places};
  geom::AlignmentOptions ao;
  ao.outer_iterations = options.align_iterations;
  std::vector<double> scales;
  for (const auto& name : rats) {
    const data::IndividualRow* ind = nullptr;
    for (const auto& r : d.individuals)
      if (r.individual == name) ind = &r;
    if (!ind) throw InputError("model: individual " + name + " is not in individuals.csv");
    const Frame* f = find_marker_frame(frames, ind->reference_session, name, ind->reference_frame, 30);
    if (!f) continue;  // no labelled markers: the rat brings no points (its C comes from keypoint lengths)
    if (std::abs(f->frame - ind->reference_frame) > 30)
      throw InputError("model: " + name + " has no labelled frame with all keypoints (or at least 3) within 30 frames of its reference frame " +
                       std::to_string(ind->reference_frame));
    // The reference frame places the markers it sees and gives C; a marker not triangulated there is placed
    // from the nearest labelled frame that has it (aligned likewise), so every marker of the rat gets a place.
    std::set<std::string> ids_all;
    for (const auto& g : frames)
      if (g.individual == name)
        for (const auto& [id, x] : g.markers) ids_all.insert(id);
    std::vector<const Frame*> order;
    for (const auto& g : frames)
      if (g.individual == name && !g.markers.empty() && g.observed_count() == K && &g != f) order.push_back(&g);
    std::stable_sort(order.begin(), order.end(), [&](const Frame* a, const Frame* b) {
      const bool sa = a->session == f->session, sb = b->session == f->session;
      if (sa != sb) return sa;
      return std::abs(a->frame - f->frame) < std::abs(b->frame - f->frame);
    });
    order.insert(order.begin(), f);
    std::map<std::string, geom::SurfacePoint> placed;
    double scale = 0;
    int alignments = 0;
    for (const Frame* g : order) {
      if (placed.size() == ids_all.size() || alignments == options.max_extra_alignments + 1) break;
      bool needed = false;
      for (const auto& [id, x] : g->markers) needed |= !placed.count(id);
      if (!needed) continue;
      Eigen::MatrixXd B(static_cast<Eigen::Index>(g->markers.size()), 3);
      std::vector<std::string> ids;
      for (const auto& [id, x] : g->markers) B.row(static_cast<Eigen::Index>(ids.size())) = x.transpose(), ids.push_back(id);
      const geom::Alignment a = align_observed(cs, *g, B, ao);
      if (alignments++ == 0) scale = a.similarity.scale;
      for (size_t j = 0; j < ids.size(); ++j) placed.emplace(ids[j], a.markers[j]);
    }
    for (const auto& [id, where] : placed) {
      m.point_names.push_back(name + "/" + id);
      m.point_places.push_back(where);
    }
    if (placed.size() < ids_all.size())
      std::fprintf(stderr, "model: %s: %zu of its %zu markers were never seen in a labelled frame with all keypoints\n",
                   name.c_str(), ids_all.size() - placed.size(), ids_all.size());
    scales.push_back(scale);
    m.rats.push_back({name, {}, {}, {}, {}});
  }
  if (m.point_names.empty()) throw InputError("model: none of the training individuals has labelled markers near its reference frame");

  // Model units: face along +x, keypoint centroid at 0, S̃ inside [-1, 1].
  const double theta = *heading(p_mm, std::vector<bool>(K, true), m.roles);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(-theta, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::RowVector3d centre = p_mm.colwise().mean();
  Eigen::MatrixXd V = (mesh_mm.V.rowwise() - centre) * R.transpose();
  m.unit_mm = V.cwiseAbs().maxCoeff();
  m.surface = {V / m.unit_mm, mesh_mm.F};
  for (size_t r = 0; r < m.rats.size(); ++r) m.rats[r] = RatParams::uniform(m.rats[r].individual, K, m.N(), 1.0 / scales[r]);
  // Everything a checkpoint stores is F32: round now, so a loaded model derives exactly what this one does.
  auto round = [](auto& x) { x = x.template cast<float>().template cast<double>(); };
  round(m.surface.V);
  m.unit_mm = float(m.unit_mm);
  for (auto* places : {&m.keypoint_places, &m.point_places})
    for (auto& p : *places) round(p.bary);
  for (auto& r : m.rats) round(r.c_p), round(r.t_p), round(r.c_b), round(r.t_b);
  m.derive();
  // Each rat's size as a new rat's is read (new_rat_params scales the met rats' C by it).
  for (auto& r : m.rats) r.size = float(m.keypoint_length_params(r.individual, frames).c_b(0));
  return m;
}

}  // namespace ratbody::model

#include "sim/tail_solve.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace ratbody::sim {

TailChain make_tail_chain(const Rig& rig, const std::vector<char>& is_tail) {
  const Skeleton& sk = rig.skeleton;
  TailChain tc;
  std::vector<int> link_of(sk.bodies.size(), -1);
  for (size_t b = 0; b < sk.bodies.size(); ++b)
    if (sk.bodies[b].name.rfind("vertebra_C", 0) == 0) {
      if (!tc.bodies.empty() && sk.bodies[b].parent != tc.bodies.back())
        throw std::logic_error("tail: " + sk.bodies[b].name + " is not the child of the vertebra before it");
      link_of[b] = static_cast<int>(tc.bodies.size());
      tc.bodies.push_back(static_cast<int>(b));
    }
  if (tc.bodies.empty()) throw std::logic_error("tail: the model has no caudal vertebrae");
  for (size_t j = 0; j < sk.joints.size(); ++j)
    if (link_of[sk.joints[j].body] >= 0 && !sk.joints[j].slide) {
      tc.joints.push_back(static_cast<int>(j));
      tc.joint_link.push_back(link_of[sk.joints[j].body]);
    }
  // forward_kinematics applies a body's joints in index order, and bodies come parents first: so do the joints
  // here, sorted by link (stable: index order within a body).
  std::vector<size_t> order(tc.joints.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return tc.joint_link[a] < tc.joint_link[b]; });
  std::vector<int> js, jl;
  for (size_t i : order) js.push_back(tc.joints[i]), jl.push_back(tc.joint_link[i]);
  tc.joints = js, tc.joint_link = jl;

  Pose rest;
  rest.q.assign(sk.joints.size(), 0.0);
  auto world = forward_kinematics(sk, rest);
  std::vector<double> lowest(tc.bodies.size(), 1e18);
  for (size_t v = 0; v < is_tail.size(); ++v) {
    if (!is_tail[v]) continue;
    const auto& w = rig.skin.weights[v];
    auto top = std::max_element(w.begin(), w.end(), [](const auto& a, const auto& b) { return a.second < b.second; });
    int b = rig.bone_body[top->first];
    if (link_of[b] < 0) continue;
    Eigen::Vector3d x = rig.skin.vertices[v];  // bind pose = rest pose
    lowest[link_of[b]] = std::min(lowest[link_of[b]], x.z());
    if (v % 2) continue;  // every other: the rings are dense
    TailChain::Point p;
    for (const auto& [bone, wt] : w) {
      int body = rig.bone_body[bone];
      p.parts.push_back({link_of[body] >= 0 ? link_of[body] : -1 - body, wt, world[body].inverse() * x});
      p.link = std::max(p.link, link_of[body]);
    }
    tc.points.push_back(std::move(p));
  }
  // The distal tail is level at rest, so there a vertebra's origin above its lowest skin point is its lying
  // height; a link without skin of its own takes its neighbour's.
  tc.lie_height.assign(tc.bodies.size(), 0.0);
  for (size_t k = 0; k < tc.bodies.size(); ++k)
    tc.lie_height[k] = lowest[k] < 1e17 ? world[tc.bodies[k]].translation().z() - lowest[k] : (k ? tc.lie_height[k - 1] : 0.0);
  // The rat stands at rest on its paws; from where its tail touches the floor there (its lowest skin point
  // within 2 mm of the paws'), the tail lies. Before that it carries the tail down from the base, as high as
  // the model's pelvis stands.
  double floor = 1e18;
  for (const auto& x : rig.skin.vertices) floor = std::min(floor, x.z());
  tc.first_lying = static_cast<int>(tc.bodies.size()) - 1;
  for (size_t k = 0; k < tc.bodies.size(); ++k)
    if (lowest[k] < floor + 2.0) {
      tc.first_lying = static_cast<int>(k);
      break;
    }
  return tc;
}

namespace {

struct ChainState {
  std::vector<Eigen::Isometry3d> link;                // world transform of each link
  std::vector<Eigen::Vector3d> axis, origin;          // world axis and anchor of each joint
};

// Forward kinematics of the tail alone: the body the tail hangs from does not move in the solve.
ChainState chain_fk(const Skeleton& sk, const TailChain& tc, const Eigen::Isometry3d& parent, const std::vector<double>& q) {
  ChainState s;
  s.link.resize(tc.bodies.size());
  s.axis.resize(tc.joints.size());
  s.origin.resize(tc.joints.size());
  size_t j = 0;
  for (size_t k = 0; k < tc.bodies.size(); ++k) {
    const auto& b = sk.bodies[tc.bodies[k]];
    Eigen::Isometry3d x = (k ? s.link[k - 1] : parent) * (Eigen::Translation3d(b.pos) * b.quat);
    for (; j < tc.joints.size() && tc.joint_link[j] == static_cast<int>(k); ++j) {
      const auto& jt = sk.joints[tc.joints[j]];
      s.origin[j] = x * jt.anchor;
      s.axis[j] = x.linear() * jt.axis;
      x.linear() = x.linear() * Eigen::AngleAxisd(q[tc.joints[j]], jt.axis).toRotationMatrix();
      x.translation() = s.origin[j] - x.linear() * jt.anchor;
    }
    s.link[k] = x;
  }
  return s;
}


// Where a part of a point is: moved by its link, or by a body the solve does not move (`fixed`: world poses).
Eigen::Vector3d part_at(const TailChain::Part& part, const ChainState& s, const std::vector<Eigen::Isometry3d>& fixed) {
  return (part.link >= 0 ? s.link[part.link] : fixed[-1 - part.link]) * part.local;
}

}  // namespace

std::vector<Eigen::Vector3d> tail_points(const Skeleton& sk, const TailChain& tc, const Pose& pose) {
  auto world = forward_kinematics(sk, pose);
  ChainState s = chain_fk(sk, tc, world[sk.bodies[tc.bodies[0]].parent], pose.q);
  std::vector<Eigen::Vector3d> out;
  out.reserve(tc.points.size());
  for (const auto& p : tc.points) {
    Eigen::Vector3d x = Eigen::Vector3d::Zero();
    for (const auto& part : p.parts) x += part.w * part_at(part, s, world);
    out.push_back(x);
  }
  return out;
}

double solve_tail(const Skeleton& sk, const TailChain& tc, Pose& pose, const TailGoal& g) {
  const int n = static_cast<int>(tc.joints.size());
  const std::vector<Eigen::Isometry3d> fixed = forward_kinematics(sk, pose);  // the bodies the solve does not move
  const Eigen::Isometry3d parent = fixed[sk.bodies[tc.bodies[0]].parent];
  // The regularisers as rows r = sqrt(w) (q_j - target_j): each a sum of squares in the joints alone.
  auto reg = [&](const std::vector<double>& q, Eigen::MatrixXd* H, Eigen::VectorXd* grad) {
    double e = 0;
    for (int i = 0; i < n; ++i) {
      const int j = tc.joints[i];
      auto add = [&](double w, double target) {
        double d = q[j] - target;
        e += w * d * d;
        if (H) (*H)(i, i) += w, (*grad)[i] += w * d;
      };
      if (g.prev) add(g.w_prev, (*g.prev)[j]);
      if (g.prev && g.prev2) add(g.w_acc, 2 * (*g.prev)[j] - (*g.prev2)[j]);
      if (g.wish) add(g.w_wish, (*g.wish)[j]);
    }
    return e;
  };
  // E, and when H is given its Gauss-Newton Hessian and gradient (of E / 2 per residual, as J^T W J, J^T W r).
  auto energy = [&](const std::vector<double>& q, Eigen::MatrixXd* H, Eigen::VectorXd* grad) {
    if (H) H->setZero(n, n), grad->setZero(n);
    ChainState s = chain_fk(sk, tc, parent, q);
    double e = 0;
    Eigen::VectorXd row(n);
    // One residual r along `dir` of a point made of `parts` (each at xs[k]): J row = sum_k w_k dir . (a_i x (x_k - o_i)).
    std::vector<Eigen::Vector3d> xs;
    auto residual = [&](double w, double r, const std::vector<TailChain::Part>& parts, const Eigen::Vector3d& dir) {
      e += w * r * r;
      if (!H) return;
      row.setZero();
      for (size_t k = 0; k < parts.size(); ++k)
        for (int i = 0; i < n && tc.joint_link[i] <= parts[k].link; ++i)
          row[i] += parts[k].w * dir.dot(s.axis[i].cross(xs[k] - s.origin[i]));
      H->selfadjointView<Eigen::Lower>().rankUpdate(row, w);
      *grad += w * r * row;
    };
    for (const auto& p : tc.points) {
      xs.clear();
      Eigen::Vector3d x = Eigen::Vector3d::Zero();
      for (const auto& part : p.parts) xs.push_back(part_at(part, s, fixed)), x += part.w * xs.back();
      double r = std::hypot(x.x(), x.y());
      if (r > g.tube_radius) residual(g.w_tube, r - g.tube_radius, p.parts, Eigen::Vector3d(x.x() / r, x.y() / r, 0));
      if (x.z() < g.floor_clearance) residual(g.w_under, x.z() - g.floor_clearance, p.parts, Eigen::Vector3d::UnitZ());
    }
    for (int k = tc.first_lying; k < static_cast<int>(tc.bodies.size()); ++k) {
      const std::vector<TailChain::Part> origin = {{k, 1.0, Eigen::Vector3d::Zero()}};
      xs = {s.link[k].translation()};
      residual(g.w_lie, xs[0].z() - tc.lie_height[k] - g.floor_clearance, origin, Eigen::Vector3d::UnitZ());
    }
    if (H) *H = H->selfadjointView<Eigen::Lower>();
    return e + reg(q, H, grad);
  };
  std::vector<double> q = pose.q;
  Eigen::MatrixXd H;
  Eigen::VectorXd grad;
  double e = energy(q, &H, &grad), lambda = 1.0;
  for (int it = 0; it < g.iterations; ++it) {
    bool stepped = false;
    for (int tries = 0; tries < 6 && !stepped; ++tries) {
      Eigen::MatrixXd A = H;
      A.diagonal().array() += lambda * (1.0 + H.diagonal().array());
      Eigen::VectorXd b = -grad;
      // A joint at its range that the descent would push further out stays there (else the clamped step is no
      // descent at all, and the solve stalls).
      for (int i = 0; i < n; ++i) {
        const auto& jt = sk.joints[tc.joints[i]];
        const double v = q[tc.joints[i]];
        if (jt.limited && ((v <= jt.lo + 1e-9 && grad[i] > 0) || (v >= jt.hi - 1e-9 && grad[i] < 0))) {
          A.row(i).setZero(), A.col(i).setZero(), A(i, i) = 1, b[i] = 0;
        }
      }
      Eigen::VectorXd dq = A.ldlt().solve(b);
      std::vector<double> trial = q;
      for (int i = 0; i < n; ++i) {
        const auto& jt = sk.joints[tc.joints[i]];
        double v = trial[tc.joints[i]] + std::clamp(dq[i], -0.3, 0.3);
        trial[tc.joints[i]] = jt.limited ? std::clamp(v, jt.lo, jt.hi) : v;
      }
      double et = energy(trial, nullptr, nullptr);
      if (et < e) {
        q = trial, stepped = true, lambda = std::max(1e-4, lambda / 4);
        e = energy(q, &H, &grad);
      } else {
        lambda *= 8;
      }
    }
    if (!stepped) break;
  }
  pose.q = q;
  return e;
}

}  // namespace ratbody::sim

// ARAP on Vulkan: the kernels arap_local, arap_rhs, arap_subst against kernels_ref on fresh random inputs
// (output NaN-poisoned, bitwise reproducible), and geom::ArapBatch on vk and ref against the CHOLMOD
// reference geom::Arap (double) to 1e-4 of the bounding-box diagonal on the welded rat with ten keypoints, an
// icosphere and a bar; batches, permutations, hard and soft constraints, warm start, passes, bad input.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <bit>
#include <cstdio>
#include <cstdlib>
#include <numeric>
#include <random>

#include "kernels_ref/arap_rhs.hpp"
#include "kernels_ref/arap_subst.hpp"
#include "kernels_ref/arap_topology.hpp"
#include "ratbody/error.hpp"
#include "ratbody/geom/arap.hpp"
#include "ratbody/geom/arap_batch.hpp"
#include "ratbody/geom/closest_point.hpp"
#include "ratbody/geom/primitives.hpp"
#include "support/welded_rat.hpp"
#include "support/kernel_harness.hpp"
#include "support/surface_points.hpp"

using namespace ratbody;
using namespace ratbody::geom;
using ratbody::test::positions;
using ratbody::test::random_surface_points;

namespace {

std::vector<float> as_floats(const std::vector<uint32_t>& w) {
  std::vector<float> f(w.size());
  std::memcpy(f.data(), w.data(), w.size() * 4);
  return f;
}

// A kernel case for arap_local or arap_rhs on a mesh's ring with random per-(vertex, frame) inputs.
KernelCase arap_case(const Mesh& mesh, uint32_t frames, bool local, uint64_t seed) {
  const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> Vr = mesh.V;
  const Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor> Fr = mesh.F;
  const auto ring = ref::arap_ring<float>(mesh.num_vertices(), mesh.num_faces(), Vr.data(), Fr.data());
  const uint32_t n = ring.n;
  KernelCase kc;
  // U: the rest pose, randomly perturbed, bent and with some vertices collapsed (rank-deficient C);
  // R (for arap_rhs): the first two rows of random matrices, not rotations (the kernel does not assume them).
  std::vector<float> in = random_vector(size_t(n) * frames * (local ? 3 : 6), seed, -1.0f, 1.0f);
  if (local)
    for (uint32_t k = 0; k < n; ++k)
      for (uint32_t b = 0; b < frames; ++b)
        for (int d = 0; d < 3; ++d) {
          float& u = in[(size_t(k) * frames + b) * 3 + d];
          u = (b % 3 == 2 && k % 7 == 0) ? 0.0f : float(Vr(k, d) * (1.0 + 0.3 * b) * (d == 2 && b % 2 ? -1 : 1)) + 0.2f * u;
        }
  kc.inputs = {as_floats(ring.offset), ring.local, ring.rhs, in};
  kc.output_size = size_t(n) * frames * (local ? 6 : 3);
  kc.run = [=](Backend& be, std::vector<Tensor>& t, Tensor& out) {
    const ArapRingTensors rt{t[0], t[1], t[2]};
    if (local)
      be.arap_local({n, frames}, rt, t[3], out);
    else
      be.arap_rhs({n, frames}, rt, t[3], out);
  };
  return kc;
}

// A random substitution walk: `rows` rows, each with up to `max_entries` entries on earlier out rows, in rows
// read through a random permutation; b has `rows` rows, x `rows` rows.
KernelCase subst_case(uint32_t rows, uint32_t k, uint32_t max_entries, uint64_t seed, uint32_t pad = 0) {
  std::mt19937_64 rng(seed);
  std::vector<uint32_t> in(rows), out(rows);
  std::iota(in.begin(), in.end(), 0u);
  std::iota(out.begin(), out.end(), 0u);
  std::shuffle(in.begin(), in.end(), rng);
  std::shuffle(out.begin(), out.end(), rng);
  std::vector<uint32_t> rw, ew;
  std::uniform_real_distribution<float> u(-1, 1);
  for (uint32_t r = 0; r < rows; ++r) {
    const uint32_t count = r == 0 ? 0 : uint32_t(rng() % std::min(r + 1, max_entries + 1));
    for (uint32_t e = 0; e < count; ++e) {
      ew.push_back(std::bit_cast<uint32_t>(u(rng) * 0.5f / float(count)));  // diagonally dominant: stays bounded
      ew.push_back(out[rng() % r]);
    }
    rw.insert(rw.end(), {uint32_t(ew.size() / 2), in[r], out[r], std::bit_cast<uint32_t>(1.0f + 0.5f * u(rng))});
  }
  KernelCase kc;
  const ref::ArapSubstBlocks bl = ref::arap_subst_blocks(rows, rw.data(), ew.data(), rows);
  kc.inputs = {as_floats(bl.block_words), as_floats(bl.entry_words), random_vector(size_t(rows) * k + pad, seed + 1)};
  kc.output_size = size_t(rows) * k + pad;
  kc.run = [=, blocks = bl.blocks](Backend& be, std::vector<Tensor>& t, Tensor& x) {
    Tensor b = t[2].slice(pad, size_t(rows) * k), xs = x.slice(pad, size_t(rows) * k);
    be.arap_subst({blocks, k, rows, rows}, t[0], t[1], b, xs);
    if (pad) {  // the skipped head of x is left as it is: give it a value so the NaN check looks at the rest
      Tensor head = x.slice(0, pad);
      be.fill(head, 0.5f);
    }
  };
  return kc;
}

using test::rat_keypoints;
using test::welded_rat;

// Frame f: the first seven rat keypoints turned nose-up by an angle that depends on f, plus a shift.
std::vector<ArapFrame> rearing_frames(const Mesh& m, const std::vector<SurfacePoint>& kp, int count) {
  std::vector<ArapFrame> frames;
  const Eigen::Vector3d pivot(-40, 0, 70);
  for (int f = 0; f < count; ++f) {
    const double deg = 10.0 + 35.0 * f / std::max(1, count - 1);
    const Eigen::Matrix3d R = Eigen::AngleAxisd(-deg * M_PI / 180, Eigen::Vector3d::UnitY()).toRotationMatrix();
    Eigen::MatrixXd T(static_cast<Eigen::Index>(kp.size()), 3);
    for (size_t k = 0; k < kp.size(); ++k) {
      const Eigen::Vector3d p = surface_point_position(m.V, m.F, kp[k]);
      T.row(k) = (k <= 6 ? Eigen::Vector3d(R * (p - pivot) + pivot) : p).transpose() + Eigen::RowVector3d(f, -0.5 * f, 0);
    }
    frames.push_back({T, {}});
  }
  return frames;
}

double max_row_distance(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B) { return (A - B).rowwise().norm().maxCoeff(); }

// Random targets: the rest positions of the constrained points, rotated, scaled a little and moved.
ArapFrame random_frame(const Mesh& m, const ArapConstraints& cons, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.6 * u(rng), Eigen::Vector3d(u(rng), u(rng), 1).normalized()).toRotationMatrix();
  const double diag = bounding_box_diagonal(m.V);
  auto move = [&](const std::vector<SurfacePoint>& pts) {
    Eigen::MatrixXd P = positions(m.V, m.F, pts);
    for (Eigen::Index i = 0; i < P.rows(); ++i)
      P.row(i) = (R * P.row(i).transpose()).transpose() + 0.05 * diag * Eigen::RowVector3d(u(rng), u(rng), u(rng));
    return P;
  };
  return {move(cons.hard), move(cons.soft)};
}

// ArapBatch on `be` against Arap on the same frames: max over frames and vertices, relative to the diagonal.
double batch_error(Backend& be, const Arap& arap, const std::vector<ArapFrame>& frames, int iterations,
                   const std::vector<Eigen::MatrixXd>& init = {}) {
  ArapBatch batch(be, arap);
  const auto got = batch.solve(frames, iterations, init);
  const auto want = arap.solve(frames, iterations, init);
  double err = 0;
  for (size_t f = 0; f < frames.size(); ++f) err = std::max(err, max_row_distance(got[f], want[f]));
  return err / bounding_box_diagonal(arap.rest().V);
}

}  // namespace

// ---- the kernels against their references -------------------------------------------------------------

// The ring form (what the kernels compute) against the per-face sums of kernels_ref (what geom::Arap uses).
TEST(arap_ring, matches_per_face_sums) {
  const Mesh m = bar(7, 3, 4, Eigen::Vector3d(35, 9, 12));
  const int n = m.num_vertices(), B = 3;
  const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> Vr = m.V;
  const Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor> Fr = m.F;
  const auto topo = ref::arap_topology<double>(n, m.num_faces(), Vr.data(), Fr.data());
  const auto ring = ref::arap_ring<float>(n, m.num_faces(), Vr.data(), Fr.data());
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<double> U(size_t(B) * n * 3), R(size_t(B) * n * 9), Rd(R.size()), bd(U.size());
  for (int b = 0; b < B; ++b)
    for (int k = 0; k < n; ++k)
      for (int d = 0; d < 3; ++d) U[(size_t(b) * n + k) * 3 + d] = Vr(k, d) * (1 + 0.2 * b) + u(rng);
  // Random rotations: the ring form reads two rows and forms the third as their cross product.
  for (size_t q = 0; q < R.size() / 9; ++q) {
    const Eigen::Matrix3d Q = Eigen::Quaterniond(Eigen::Vector4d(u(rng), u(rng), u(rng), u(rng)).normalized()).toRotationMatrix();
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) R[9 * q + 3 * r + c] = Q(r, c);
  }
  ref::arap_local<double>(topo.view(), B, U.data(), Rd.data());
  ref::arap_rhs<double>(topo.view(), B, R.data(), bd.data());
  const std::vector<float> Uf(U.begin(), U.end()), Rf(R.begin(), R.end());
  // The ring kernels' R holds the first two rows of each rotation.
  std::vector<float> Rr(R.size() / 9 * 6), Rf6(Rr.size()), br(U.size());
  for (size_t q = 0; q < R.size() / 9; ++q)
    for (int i = 0; i < 6; ++i) Rf6[6 * q + i] = Rf[9 * q + i];
  const ref::ArapStrides frame_major{size_t(n), 1};
  ref::arap_local_ring(n, B, ring.offset.data(), ring.local.data(), Uf.data(), Rr.data(), frame_major);
  ref::arap_rhs_ring(n, B, ring.offset.data(), ring.rhs.data(), Rf6.data(), br.data(), frame_major);
  double dr = 0, db = 0, bmax = 0;
  for (size_t q = 0; q < R.size() / 9; ++q)
    for (int i = 0; i < 6; ++i) dr = std::max(dr, std::abs(Rr[6 * q + i] - Rd[9 * q + i]));
  for (size_t i = 0; i < bd.size(); ++i) db = std::max(db, std::abs(br[i] - bd[i])), bmax = std::max(bmax, std::abs(bd[i]));
  EXPECT_LT(dr, 1e-4);
  EXPECT_LT(db, 1e-5 * bmax);
  EXPECT_GT(bmax, 0.0);
}

TEST(arap_local, matches_reference) {
  for (uint32_t frames : {1u, 3u, 8u}) {
    const KernelCase kc = arap_case(icosphere(2, 10.0), frames, true, 10 + frames);
    ratbody::test::expect_matches_reference(kc, 1e-10, "arap_local frames=" + std::to_string(frames));
    ratbody::test::expect_bitwise_reproducible(kc, "arap_local");
  }
  const KernelCase bar_case = arap_case(bar(9, 3, 4, Eigen::Vector3d(40, 8, 10)), 5, true, 3);
  ratbody::test::expect_matches_reference(bar_case, 1e-10, "arap_local bar");
}

// Eight frames per invocation (the tuning override of the vk backend; four is the default).
TEST(arap_ring, eight_frames_per_invocation_match_reference) {
  setenv("RATBODY_ARAP_FB", "8", 1);
  for (bool local : {true, false}) {
    const KernelCase kc = arap_case(icosphere(2, 10.0), 16, local, 40 + local);
    ratbody::test::expect_matches_reference(kc, 1e-10, local ? "arap_local FB=8" : "arap_rhs FB=8");
  }
  unsetenv("RATBODY_ARAP_FB");
}

TEST(arap_rhs, matches_reference) {
  for (uint32_t frames : {1u, 4u, 7u}) {
    const KernelCase kc = arap_case(icosphere(2, 10.0), frames, false, 20 + frames);
    ratbody::test::expect_matches_reference(kc, 1e-11, "arap_rhs frames=" + std::to_string(frames));
    ratbody::test::expect_bitwise_reproducible(kc, "arap_rhs");
  }
}

TEST(arap_subst, matches_reference) {
  // vec4 and scalar columns; a walk longer than one dispatch; an offset; k large enough for 2, 4, 8 and 16
  // column vec4s per invocation (the vk backend picks by k); walks longer than one dispatch with 2 and 16.
  struct S {
    uint32_t rows, k, max_entries, pad;
  };
  for (const S& c : {S{50, 8, 6, 0}, S{37, 3, 5, 0}, S{3000, 12, 40, 0}, S{2000, 5, 30, 2}, S{400, 16, 9, 4}, S{150, 128, 5, 0},
                    S{200, 256, 7, 0}, S{257, 512, 9, 4}, S{300, 4096, 12, 0}, S{3000, 128, 40, 0}, S{3000, 192, 40, 0}, S{3000, 256, 40, 0}, S{3000, 1024, 40, 0}, S{3000, 1024, 40, 4}}) {
    const KernelCase kc = subst_case(c.rows, c.k, c.max_entries, c.rows + c.k);
    const std::string label = "arap_subst rows=" + std::to_string(c.rows) + " k=" + std::to_string(c.k);
    ratbody::test::expect_matches_reference(kc, 1e-10, label);
    ratbody::test::expect_bitwise_reproducible(kc, label);
  }
}

TEST(arap_subst, rejects_overlap_and_misaligned_words) {
  // One block of one row that reads nothing: x[0] = b[0].
  std::vector<uint32_t> block(ref::kSubstBlockWords, 0u);
  block[1] = 1;
  block[12] = std::bit_cast<uint32_t>(1.0f);
  for (auto& be : ratbody::test::both_backends()) {
    Tensor rows = be->tensor_u32(block);
    Tensor entries = be->tensor(0), x = be->tensor(8);
    Tensor b = x.slice(2, 4), xs = x.slice(4, 4);
    EXPECT_THROW(be->arap_subst({1, 4, 1, 1}, rows, entries, b, xs), std::invalid_argument) << be->name();
    Tensor rows2 = be->tensor(ref::kSubstBlockWords + 4);
    Tensor r1 = rows2.slice(1, ref::kSubstBlockWords);
    Tensor bb = be->tensor(4), xx = be->tensor(4);
    EXPECT_THROW(be->arap_subst({1, 4, 1, 1}, r1, entries, bb, xx), std::invalid_argument) << be->name();
    Tensor entries_odd = be->tensor(ref::kSubstEntryWords - 1);
    EXPECT_THROW(be->arap_subst({1, 4, 1, 1}, rows, entries_odd, bb, xx), std::invalid_argument) << be->name();
    be->arap_subst({1, 4, 1, 1}, rows, entries, bb, xx);  // the same call, well formed, runs
  }
}

// The blocked form (what both backends run) computes the walk of the row form it was built from.
TEST(arap_subst, blocked_form_equals_row_walk) {
  for (uint32_t rows : {1u, 3u, 4u, 5u, 9u, 301u}) {
    std::mt19937_64 rng(rows);
    std::uniform_real_distribution<float> u(-1, 1);
    std::vector<uint32_t> out(rows), rw, ew;
    std::iota(out.begin(), out.end(), 0u);
    std::shuffle(out.begin(), out.end(), rng);
    for (uint32_t r = 0; r < rows; ++r) {
      const uint32_t count = r == 0 ? 0 : uint32_t(rng() % std::min(r + 1, 12u));
      for (uint32_t e = 0; e < count; ++e) {
        ew.push_back(std::bit_cast<uint32_t>(u(rng) * 0.5f / float(count)));
        ew.push_back(out[rng() % r]);  // repeats allowed: the block sums them
      }
      rw.insert(rw.end(), {uint32_t(ew.size() / 2), uint32_t(rng() % rows), out[r], std::bit_cast<uint32_t>(1.0f + 0.5f * u(rng))});
    }
    const uint32_t k = 3;
    const std::vector<float> b = ratbody::random_vector(size_t(rows) * k, rows + 7);
    std::vector<float> want(b.size(), std::nanf("")), got(b.size(), std::nanf(""));
    ref::arap_subst_rows(rows, k, rw.data(), ew.data(), b.data(), want.data());
    const ref::ArapSubstBlocks bl = ref::arap_subst_blocks(rows, rw.data(), ew.data(), rows);
    EXPECT_EQ(bl.blocks, (rows + ref::kSubstBlock - 1) / ref::kSubstBlock);
    ref::arap_subst(bl.blocks, k, bl.block_words.data(), bl.entry_words.data(), b.data(), got.data());
    EXPECT_LE(ratbody::normalised_error(got, want), 1e-12) << rows << " rows";
  }
}

TEST(arap_subst, blocked_form_rejects_bad_walks) {
  const uint32_t one = std::bit_cast<uint32_t>(1.0f), half = std::bit_cast<uint32_t>(0.5f);
  // Row 0 reads x[1], which row 1 writes only after it.
  const std::vector<uint32_t> late_rows = {1, 0, 0, one, 1, 1, 1, one}, late_entries = {half, 1};
  EXPECT_THROW(ref::arap_subst_blocks(2, late_rows.data(), late_entries.data(), 2), std::invalid_argument);
  // Two rows write x[0].
  const std::vector<uint32_t> twice_rows = {0, 0, 0, one, 0, 1, 0, one};
  EXPECT_THROW(ref::arap_subst_blocks(2, twice_rows.data(), late_entries.data(), 2), std::invalid_argument);
  // A row writes past x.
  EXPECT_THROW(ref::arap_subst_blocks(2, late_rows.data(), late_entries.data(), 1), std::invalid_argument);
}

// ---- ArapBatch against the CHOLMOD reference -------------------------------------------------------------

TEST(ArapBatch, RatWithTenKeypointsMatchesReferenceOnBothBackends) {
  const Mesh m = welded_rat();
  ASSERT_EQ(m.num_vertices(), 5376);
  ArapConstraints cons;
  cons.hard = rat_keypoints(m);
  const Arap arap(m, cons);
  const auto frames = rearing_frames(m, cons.hard, 4);
  for (auto& be : ratbody::test::both_backends()) {
    const double err = batch_error(*be, arap, frames, 10);
    std::printf("rat, 10 keypoints, 4 frames, 10 iterations: %s max error %.2e of the diagonal\n", be->name().c_str(), err);
    EXPECT_LT(err, 1e-4) << be->name();
  }
}

// Batches large enough for 2 and 16 column vec4s per invocation in arap_subst, whose walks of the rat's factor
// span many dispatches (the driver's loop-iteration limit once cut them short silently: errors of ~800 mm).
TEST(ArapBatch, RatLargeBatchesOnVkMatchReference) {
  const Mesh m = welded_rat();
  ArapConstraints cons;
  cons.hard = rat_keypoints(m);
  const Arap arap(m, cons);
  auto vk = ratbody::test::vk_backend();
  for (int B : {64, 344}) {
    const double err = batch_error(*vk, arap, rearing_frames(m, cons.hard, B), 3);
    std::printf("rat, %d frames, 3 iterations: vk max error %.2e of the diagonal\n", B, err);
    EXPECT_LT(err, 1e-4) << B;
  }
}

TEST(ArapBatch, SmallMeshesMatchReferenceWithHardAndSoftConstraints) {
  struct Case {
    std::string name;
    Mesh mesh;
  };
  for (const Case& c : {Case{"icosphere", icosphere(3, 20.0)}, Case{"bar", bar(16, 3, 3, Eigen::Vector3d(80, 15, 15))}}) {
    for (bool soft : {false, true}) {
      ArapConstraints cons;
      cons.hard = random_surface_points(c.mesh, soft ? 2 : 6, 7);
      if (soft) {
        cons.soft = random_surface_points(c.mesh, 8, 8);
        cons.soft_weights = {1, 2, 0.5, 10, 0, 3, 100, 0.1};
      }
      const Arap arap(c.mesh, cons);
      std::vector<ArapFrame> frames;
      for (unsigned f = 0; f < 5; ++f) frames.push_back(random_frame(c.mesh, cons, 100 * f + soft));
      auto vk = ratbody::test::vk_backend();
      const double err = batch_error(*vk, arap, frames, 8);
      EXPECT_LT(err, 1e-4) << c.name << (soft ? " with soft constraints" : "");
    }
  }
}

TEST(ArapBatch, OnlySoftConstraintsAndWarmStart) {
  const Mesh m = icosphere(2, 15.0);
  ArapConstraints cons;
  cons.soft = random_surface_points(m, 10, 3);
  cons.soft_weights.assign(10, 5.0);
  const Arap arap(m, cons);
  std::vector<ArapFrame> frames = {random_frame(m, cons, 1), random_frame(m, cons, 2), random_frame(m, cons, 3), random_frame(m, cons, 4)};
  const auto warm = arap.solve(frames, 3);  // the previous frames' results
  auto vk = ratbody::test::vk_backend();
  EXPECT_LT(batch_error(*vk, arap, frames, 6), 1e-4);
  EXPECT_LT(batch_error(*vk, arap, frames, 4, warm), 1e-4);
  // Zero iterations return the initial poses.
  ArapBatch batch(*vk, arap);
  const auto same = batch.solve(frames, 0, warm);
  for (size_t f = 0; f < frames.size(); ++f) EXPECT_LT(max_row_distance(same[f], warm[f]), 1e-5 * bounding_box_diagonal(m.V));
}

TEST(ArapBatch, BatchEqualsPerFramePermutingPermutesAndHardConstraintsHold) {
  const Mesh m = bar(12, 3, 3, Eigen::Vector3d(60, 12, 12));
  const double diag = bounding_box_diagonal(m.V);
  ArapConstraints cons;
  cons.hard = random_surface_points(m, 5, 11);
  cons.soft = random_surface_points(m, 3, 12);
  cons.soft_weights = {1, 4, 0.5};
  const Arap arap(m, cons);
  std::vector<ArapFrame> frames;
  for (unsigned f = 0; f < 8; ++f) frames.push_back(random_frame(m, cons, f + 50));
  auto vk = ratbody::test::vk_backend();
  ArapBatch batch(*vk, arap);
  const auto all = batch.solve(frames, 6);
  for (size_t f = 0; f < frames.size(); ++f) {
    const Eigen::MatrixXd one = batch.solve(std::vector<ArapFrame>{frames[f]}, 6).front();
    EXPECT_LT(max_row_distance(one, all[f]), 1e-6 * diag) << f;
    const Eigen::MatrixXd at_hard = positions(all[f], m.F, cons.hard);
    EXPECT_LT(max_row_distance(at_hard, frames[f].hard_targets), 1e-5 * diag) << f;
  }
  std::vector<int> order = {3, 7, 0, 5, 1, 6, 2, 4};
  std::vector<ArapFrame> permuted;
  for (int f : order) permuted.push_back(frames[f]);
  const auto out = batch.solve(permuted, 6);
  for (size_t i = 0; i < order.size(); ++i) EXPECT_EQ(max_row_distance(out[i], all[order[i]]), 0.0) << i;
}

TEST(ArapBatch, ManyFramesRunInSeveralPasses) {
  const Mesh m = icosphere(1, 10.0);
  ArapConstraints cons;
  cons.hard = random_surface_points(m, 4, 2);
  const Arap arap(m, cons);
  auto vk = ratbody::test::vk_backend();
  ArapBatch batch(*vk, arap);
  const int B = batch.max_frames_per_pass() + 6;
  std::vector<ArapFrame> frames;
  for (int f = 0; f < B; ++f) frames.push_back(random_frame(m, cons, f));
  const auto got = batch.solve(frames, 2);
  const auto want = arap.solve(frames, 2);
  double err = 0;
  for (int f = 0; f < B; ++f) err = std::max(err, max_row_distance(got[f], want[f]));
  EXPECT_LT(err, 1e-4 * bounding_box_diagonal(m.V));
}

TEST(ArapBatch, BadInput) {
  const Mesh m = icosphere(1, 10.0);
  ArapConstraints cons;
  cons.hard = random_surface_points(m, 3, 2);
  const Arap arap(m, cons);
  auto ref = ratbody::test::ref_backend();
  ArapBatch batch(*ref, arap);
  EXPECT_THROW(batch.solve({ArapFrame{Eigen::MatrixXd::Zero(2, 3), {}}}, 1), InputError);
  EXPECT_THROW(batch.solve({ArapFrame{Eigen::MatrixXd::Zero(3, 3), {}}}, -1), InputError);
  EXPECT_THROW(batch.solve({ArapFrame{Eigen::MatrixXd::Zero(3, 3), {}}}, 1, {Eigen::MatrixXd::Zero(5, 3)}), InputError);
  Eigen::MatrixXd nan = Eigen::MatrixXd::Zero(3, 3);
  nan(1, 1) = std::nan("");
  EXPECT_THROW(batch.solve({ArapFrame{nan, {}}}, 1), InputError);
}

// Training GaussianRat and the one-scene baseline (include/ratbody/splat/train.hpp).
#include "ratbody/splat/train.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <cstdio>
#include <random>
#include <sstream>

#include "ratbody/error.hpp"
#include "ratbody/io/safetensors.hpp"

namespace ratbody::splat {
namespace {

constexpr const char* kFormat = "ratbody.gaussians";

std::uint64_t mix(std::uint64_t a, std::uint64_t b) {  // splitmix64 of a combination: seeds per pass / round
  std::uint64_t z = a * 0x9E3779B97F4A7C15ull + b + 0x632BE59BD9B4E019ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

struct Field {
  std::string name;
  int cols = 0;
  bool place = false;  // its learning rate decays
  std::vector<float> value, m, v;
};

Eigen::MatrixXd as_matrix(const Field& f, int n) {
  Eigen::MatrixXd r(n, f.cols);
  for (int i = 0; i < n; ++i)
    for (int c = 0; c < f.cols; ++c) r(i, c) = f.value[size_t(i) * f.cols + c];
  return r;
}

std::vector<float> as_floats(const Eigen::MatrixXd& m) {
  std::vector<float> r(size_t(m.rows()) * m.cols());
  for (Eigen::Index i = 0; i < m.rows(); ++i)
    for (Eigen::Index c = 0; c < m.cols(); ++c) r[size_t(i) * m.cols() + c] = float(m(i, c));
  return r;
}

Field make_field(const std::string& name, const Eigen::MatrixXd& value, bool place) {
  Field f;
  f.name = name;
  f.cols = static_cast<int>(value.cols());
  f.place = place;
  f.value = as_floats(value);
  f.m.assign(f.value.size(), 0.0f);
  f.v.assign(f.value.size(), 0.0f);
  return f;
}

GaussiansWorld upload(Backend& be, const WorldGaussians& w) {
  GaussiansWorld g;
  g.n = static_cast<uint32_t>(w.size());
  g.means = be.tensor(as_floats(w.means));
  g.covs = be.tensor(as_floats(w.covs));
  g.opacity = be.tensor(as_floats(w.opacity));
  g.colour = be.tensor(as_floats(w.colour));
  if (w.sh1.size() > 0) g.sh1 = be.tensor(as_floats(w.sh1));
  return g;
}

Eigen::MatrixXd download(Backend& be, const Tensor& t, int n, int cols) {
  const std::vector<float> v = be.read(t);
  if (v.size() != size_t(n) * cols) throw std::runtime_error("splat: gradient tensor of unexpected size");
  Eigen::MatrixXd r(n, cols);
  for (int i = 0; i < n; ++i)
    for (int c = 0; c < cols; ++c) r(i, c) = v[size_t(i) * cols + c];
  return r;
}

void check_view(const SplatView& v, int frames) {
  if (v.frame < 0 || v.frame >= frames)
    throw InputError("splat training: view " + v.name + " names frame " + std::to_string(v.frame) + " of " +
                     std::to_string(frames));
  if (v.camera.width == 0 || v.camera.height == 0 ||
      v.image.size() != size_t(v.camera.width) * v.camera.height * 3)
    throw InputError("splat training: view " + v.name + ": image of " + std::to_string(v.image.size()) +
                     " values for a " + std::to_string(v.camera.width) + "x" + std::to_string(v.camera.height) +
                     " camera");
}

}  // namespace

std::uint64_t faces_hash(const Eigen::MatrixXi& F) {
  std::uint64_t h = 1469598103934665603ull;
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (Eigen::Index c = 0; c < F.cols(); ++c) {
      const std::uint32_t w = static_cast<std::uint32_t>(F(f, c));
      for (int b = 0; b < 4; ++b) h = (h ^ ((w >> (8 * b)) & 0xFFu)) * 1099511628211ull;
    }
  return h;
}

struct SplatTrainer::State {
  Backend* be = nullptr;
  SplatTrainOptions opt;
  bool bound = true;
  Eigen::MatrixXi F;
  int vertices = 0;
  std::vector<int> face;
  std::vector<Field> fields;
  int n = 0;
  int iteration = 0;
  std::uint32_t adam_step = 0;
  std::vector<float> grad_accum, grad_count;

  Field& field(const std::string& name) {
    for (auto& f : fields)
      if (f.name == name) return f;
    throw std::logic_error("splat: no field " + name);
  }
  const Field& field(const std::string& name) const { return const_cast<State*>(this)->field(name); }
  int pose_dim() const {
    for (const auto& f : fields)
      if (f.name == "pose_weights") return f.cols;
    return 0;
  }
  bool has_sh1() const {
    for (const auto& f : fields)
      if (f.name == "sh1") return true;
    return false;
  }

  BoundGaussians bound_gaussians() const {
    BoundGaussians g;
    g.face = Eigen::Map<const Eigen::VectorXi>(face.data(), n);
    g.bary = as_matrix(field("bary"), n);
    g.offset = as_matrix(field("offset"), n);
    g.pose_weights = pose_dim() ? as_matrix(field("pose_weights"), n) : Eigen::MatrixXd(n, 0);
    g.log_scale = as_matrix(field("log_scale"), n);
    g.rotation = as_matrix(field("rotation"), n);
    g.opacity = as_matrix(field("opacity"), n);
    g.colour = as_matrix(field("colour"), n);
    if (has_sh1()) g.sh1 = as_matrix(field("sh1"), n);
    return g;
  }
  FreeGaussians free_gaussians() const {
    return {as_matrix(field("means"), n), as_matrix(field("log_scale"), n), as_matrix(field("rotation"), n),
            as_matrix(field("opacity"), n), as_matrix(field("colour"), n),
            has_sh1() ? as_matrix(field("sh1"), n) : Eigen::MatrixXd()};
  }
  WorldGaussians world(const SplatFrame& fr) const {
    if (!bound) return free_world(free_gaussians());
    if (fr.vertices.rows() != vertices)
      throw InputError("splat: a frame's mesh has " + std::to_string(fr.vertices.rows()) + " vertices, the Gaussians' " +
                       std::to_string(vertices));
    return bind(fr.vertices, F, bound_gaussians(), fr.pose);
  }
  double lr_of(const Field& f) const {
    const SplatLearningRates& lr = opt.lr;
    double base = 0;
    if (f.name == "bary") base = lr.bary;
    else if (f.name == "offset") base = lr.offset;
    else if (f.name == "pose_weights") base = lr.pose_weights;
    else if (f.name == "means") base = lr.means;
    else if (f.name == "log_scale") base = lr.log_scale;
    else if (f.name == "rotation") base = lr.rotation;
    else if (f.name == "opacity") base = lr.opacity;
    else if (f.name == "colour") base = lr.colour;
    else if (f.name == "sh1") base = lr.sh1;
    if (!f.place || opt.iterations <= 1) return base;
    const double t = std::clamp(double(iteration) / (opt.iterations - 1), 0.0, 1.0);
    return base * std::pow(lr.final_fraction, t);
  }
  void densify(const std::vector<SplatFrame>& frames);
  // Opacities down to at most opacity_reset_value (as logits), the field's Adam moments to zero (3DGS).
  void reset_opacity() {
    const double v = opt.densify.opacity_reset_value;
    const float ceiling = float(std::log(v / (1 - v)));
    Field& op = field("opacity");
    for (float& x : op.value) x = std::min(x, ceiling);
    std::fill(op.m.begin(), op.m.end(), 0.0f);
    std::fill(op.v.begin(), op.v.end(), 0.0f);
  }
};

SplatTrainer::SplatTrainer(std::unique_ptr<State> s) : s_(std::move(s)) {}
SplatTrainer::~SplatTrainer() = default;
SplatTrainer::SplatTrainer(SplatTrainer&&) noexcept = default;

namespace {
void check_options(const SplatTrainOptions& o) {
  if (o.iterations < 0) throw InputError("splat training: iterations must be non-negative");
  if (o.densify.every <= 0) throw InputError("splat training: densify.every must be positive");
  if (o.densify.opacity_reset_every < 0) throw InputError("splat training: opacity_reset_every must be non-negative");
  if (!(o.densify.opacity_reset_value > 0 && o.densify.opacity_reset_value < 1))
    throw InputError("splat training: opacity_reset_value must be in (0, 1)");
  if (!(o.densify.grow_fraction >= 0 && o.densify.grow_fraction <= 1))
    throw InputError("splat training: densify.grow_fraction must be in [0, 1]");
  if (!(o.lr.final_fraction > 0)) throw InputError("splat training: lr.final_fraction must be positive");
}
}  // namespace

SplatTrainer::SplatTrainer(Backend& be, const Eigen::MatrixXi& F, int vertices, const BoundGaussians& init,
                           const SplatTrainOptions& options)
    : s_(std::make_unique<State>()) {
  check_options(options);
  if (F.rows() >= (1 << 24)) throw InputError("splat training: more than 2^24 faces");
  // Validates shapes and face ids against the mesh (its vertex positions do not matter here).
  validate_binding(Eigen::MatrixXd::Zero(vertices, 3), F, init, Eigen::VectorXd::Zero(init.pose_dim()));
  State& s = *s_;
  s.be = &be;
  s.opt = options;
  s.bound = true;
  s.F = F;
  s.vertices = vertices;
  s.n = init.size();
  s.face.assign(init.face.data(), init.face.data() + s.n);
  s.fields.push_back(make_field("bary", init.bary, true));
  s.fields.push_back(make_field("offset", init.offset, true));
  if (init.pose_dim()) s.fields.push_back(make_field("pose_weights", init.pose_weights, false));
  s.fields.push_back(make_field("log_scale", init.log_scale, false));
  s.fields.push_back(make_field("rotation", init.rotation, false));
  s.fields.push_back(make_field("opacity", init.opacity, false));
  s.fields.push_back(make_field("colour", init.colour, false));
  if (init.sh_degree() == 1) s.fields.push_back(make_field("sh1", init.sh1, false));
  s.grad_accum.assign(s.n, 0.0f);
  s.grad_count.assign(s.n, 0.0f);
}

SplatTrainer::SplatTrainer(Backend& be, const FreeGaussians& init, const SplatTrainOptions& options)
    : s_(std::make_unique<State>()) {
  check_options(options);
  validate_free(init);
  if (init.size() == 0) throw InputError("splat training: no Gaussians to train");
  State& s = *s_;
  s.be = &be;
  s.opt = options;
  s.bound = false;
  s.n = init.size();
  s.fields.push_back(make_field("means", init.means, true));
  s.fields.push_back(make_field("log_scale", init.log_scale, false));
  s.fields.push_back(make_field("rotation", init.rotation, false));
  s.fields.push_back(make_field("opacity", init.opacity, false));
  s.fields.push_back(make_field("colour", init.colour, false));
  if (init.sh1.size() > 0) s.fields.push_back(make_field("sh1", init.sh1, false));
  s.grad_accum.assign(s.n, 0.0f);
  s.grad_count.assign(s.n, 0.0f);
}

int SplatTrainer::iteration() const { return s_->iteration; }
int SplatTrainer::size() const { return s_->n; }
bool SplatTrainer::bound() const { return s_->bound; }
int SplatTrainer::sh_degree() const { return s_->has_sh1() ? 1 : 0; }
WorldGaussians SplatTrainer::world(const SplatFrame& frame) const { return s_->world(frame); }

SplatModel SplatTrainer::model() const {
  SplatModel m;
  m.bound = s_->bound;
  if (m.bound) m.gaussians = s_->bound_gaussians();
  else m.free = s_->free_gaussians();
  m.mesh_vertices = s_->vertices;
  m.mesh_faces = static_cast<int>(s_->F.rows());
  m.mesh_hash = m.bound ? faces_hash(s_->F) : 0;
  m.iteration = s_->iteration;
  m.background = s_->opt.render.background;
  return m;
}

SplatStep SplatTrainer::step(const std::vector<SplatFrame>& frames, const std::vector<SplatView>& views) {
  State& s = *s_;
  Backend& be = *s.be;
  if (views.empty()) throw InputError("splat training: no training views");
  const int nv = static_cast<int>(views.size());
  const int pass = s.iteration / nv, pos = s.iteration % nv;
  std::vector<int> order(nv);
  std::iota(order.begin(), order.end(), 0);
  std::mt19937_64 rng(mix(s.opt.seed, 1000003ull + std::uint64_t(pass)));
  std::shuffle(order.begin(), order.end(), rng);
  const SplatView& view = views[order[pos]];
  const int nframes = s.bound ? static_cast<int>(frames.size()) : std::max<int>(1, static_cast<int>(frames.size()));
  check_view(view, nframes);
  const SplatFrame empty;
  const SplatFrame& frame = s.bound ? frames[view.frame] : (frames.empty() ? empty : frames[view.frame]);

  const WorldGaussians w = s.world(frame);
  const GaussiansWorld gw = upload(be, w);
  const RenderOutput out = render(be, view.camera, gw, s.opt.render);
  const Tensor target = be.tensor(view.image);
  const SsimLoss loss = ssim_loss(be, view.camera.width, view.camera.height, out.image, target, s.opt.loss);
  const GaussianGrads gg = render_backward(be, view.camera, gw, s.opt.render, out, loss.d_image);
  const int n = s.n;
  WorldGradients wg;
  wg.means = download(be, gg.means, n, 3);
  wg.covs = download(be, gg.covs, n, 6);
  wg.opacity = download(be, gg.opacity, n, 1);
  wg.colour = download(be, gg.colour, n, 3);
  if (s.has_sh1()) wg.sh1 = download(be, gg.sh1, n, 9);
  SplatStep st;
  {
    const std::vector<float> img = be.read(out.image);
    st.psnr = psnr(img, view.image, view.camera.width, view.camera.height);
  }
  st.loss = loss.value, st.l1 = loss.l1, st.ssim = loss.ssim;
  for (int i = 0; i < n; ++i) {
    const double gm = wg.means.row(i).norm();
    const bool seen = gm > 0 || wg.covs.row(i).squaredNorm() > 0 || wg.opacity[i] != 0 || wg.colour.row(i).squaredNorm() > 0;
    if (seen) s.grad_accum[i] += float(gm), s.grad_count[i] += 1.0f;
  }
  // Gradients per field, in the fields' layout.
  std::vector<std::vector<float>> grads;
  if (s.bound) {
    const BindingGradients bg = bind_backward(frame.vertices, s.F, s.bound_gaussians(), frame.pose, wg);
    for (const Field& f : s.fields) {
      if (f.name == "bary") grads.push_back(as_floats(bg.params.bary));
      else if (f.name == "offset") grads.push_back(as_floats(bg.params.offset));
      else if (f.name == "pose_weights") grads.push_back(as_floats(bg.params.pose_weights));
      else if (f.name == "log_scale") grads.push_back(as_floats(bg.params.log_scale));
      else if (f.name == "rotation") grads.push_back(as_floats(bg.params.rotation));
      else if (f.name == "opacity") grads.push_back(as_floats(bg.params.opacity));
      else if (f.name == "colour") grads.push_back(as_floats(bg.params.colour));
      else if (f.name == "sh1") grads.push_back(as_floats(bg.params.sh1));
    }
  } else {
    const FreeGaussians fg = free_backward(s.free_gaussians(), wg);
    grads = {as_floats(fg.means), as_floats(fg.log_scale), as_floats(fg.rotation), as_floats(fg.opacity),
             as_floats(fg.colour)};
    if (s.has_sh1()) grads.push_back(as_floats(fg.sh1));
  }
  if (grads.size() != s.fields.size()) throw std::logic_error("splat: a field without its gradient");
  // One Adam step per field on the backend.
  ++s.adam_step;
  for (size_t k = 0; k < s.fields.size(); ++k) {
    Field& f = s.fields[k];
    AdamWOp op;
    op.lr = float(s.lr_of(f));
    op.beta1 = 0.9f, op.beta2 = 0.999f, op.eps = 1e-15f, op.weight_decay = 0.0f;
    op.step = s.adam_step;
    Tensor p = be.tensor(f.value), g = be.tensor(grads[k]), m = be.tensor(f.m), v = be.tensor(f.v);
    be.adamw(op, p, g, m, v);
    f.value = be.read(p);
    f.m = be.read(m);
    f.v = be.read(v);
  }
  ++s.iteration;
  const SplatDensify& d = s.opt.densify;
  const int until = d.until > 0 ? d.until : s.opt.iterations / 2;
  if (d.enabled && s.iteration >= d.from && s.iteration < until && s.iteration % d.every == 0) {
    s.densify(frames);
    st.densified = true;
  }
  if (d.enabled && d.opacity_reset_every > 0 && s.iteration < until && s.iteration % d.opacity_reset_every == 0) {
    s.reset_opacity();
    st.opacity_reset = true;
  }
  st.iteration = s.iteration;
  st.gaussians = s.n;
  return st;
}

void SplatTrainer::State::densify(const std::vector<SplatFrame>& frames) {
  std::mt19937_64 rng(mix(opt.seed, 7000001ull + std::uint64_t(iteration)));
  std::normal_distribution<double> normal(0.0, 1.0);
  // Sizes and the extent in world mm (bound: on the first frame's mesh).
  const SplatFrame empty;
  const WorldGaussians w = world(bound ? frames.at(0) : (frames.empty() ? empty : frames[0]));
  const Eigen::Vector3d lo = w.means.colwise().minCoeff(), hi = w.means.colwise().maxCoeff();
  const double extent = (hi - lo).norm();
  std::vector<double> size(n);
  for (int i = 0; i < n; ++i) {
    const auto& c = w.covs.row(i);
    size[i] = std::sqrt(std::max({c[0], c[3], c[5]}));
  }
  // Which to grow: the top grow_fraction by mean position gradient (seen at least once).
  std::vector<int> cand;
  for (int i = 0; i < n; ++i)
    if (grad_count[i] > 0) cand.push_back(i);
  std::stable_sort(cand.begin(), cand.end(), [&](int a, int b) {
    return grad_accum[a] / grad_count[a] > grad_accum[b] / grad_count[b];
  });
  int grow = static_cast<int>(std::floor(opt.densify.grow_fraction * n));
  grow = std::min<int>(grow, static_cast<int>(cand.size()));
  grow = std::max(0, std::min(grow, opt.densify.max_gaussians - n));
  std::vector<int> grown(cand.begin(), cand.begin() + grow);
  std::sort(grown.begin(), grown.end());
  // Which to keep: opacity above the floor, or the most opaque of its face.
  std::vector<char> keep(n, 1);
  const Field& op = field("opacity");
  const float floor_logit = float(std::log(opt.densify.prune_opacity / (1 - opt.densify.prune_opacity)));
  for (int i = 0; i < n; ++i) keep[i] = op.value[i] >= floor_logit;
  if (bound) {
    std::vector<int> best(F.rows(), -1);
    for (int i = 0; i < n; ++i)
      if (best[face[i]] < 0 || op.value[i] > op.value[best[face[i]]]) best[face[i]] = i;
    for (int b : best)
      if (b >= 0) keep[b] = 1;
  } else if (std::none_of(keep.begin(), keep.end(), [](char k) { return k; })) {
    keep[std::max_element(op.value.begin(), op.value.end()) - op.value.begin()] = 1;
  }
  // Split or clone each grown Gaussian: a split parent and its child shrink by 1.6 and move apart.
  struct Child {
    int parent;
    std::vector<float> delta_place;  // added to the place field of the child
  };
  std::vector<Child> children;
  std::vector<std::pair<int, std::vector<float>>> parent_moves;
  const double ls = std::log(1.6);
  Field& scale = field("log_scale");
  for (int i : grown) {
    if (!keep[i]) continue;
    const bool split = size[i] > opt.densify.split_size * extent;
    Child c{i, {}};
    if (split) {
      for (int k = 0; k < 3; ++k) scale.value[size_t(i) * 3 + k] -= float(ls);
      if (bound) {
        for (int k = 0; k < 3; ++k) field("bary").value[size_t(i) * 3 + k] += float(0.5 * normal(rng));
        for (int k = 0; k < 3; ++k) c.delta_place.push_back(float(0.5 * normal(rng)));
      } else {
        // 3DGS: both at a sample of the parent's distribution.
        const float* qr = &field("rotation").value[size_t(i) * 4];
        const Eigen::Vector4d q(qr[0], qr[1], qr[2], qr[3]);
        const Eigen::Matrix3d R = Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized().toRotationMatrix();
        Eigen::Vector3d sd;
        for (int k = 0; k < 3; ++k) sd[k] = std::exp(double(scale.value[size_t(i) * 3 + k]) + ls);
        Eigen::Vector3d z1(normal(rng), normal(rng), normal(rng)), z2(normal(rng), normal(rng), normal(rng));
        const Eigen::Vector3d d1 = R * sd.cwiseProduct(z1), d2 = R * sd.cwiseProduct(z2);
        for (int k = 0; k < 3; ++k) field("means").value[size_t(i) * 3 + k] += float(d1[k]);
        for (int k = 0; k < 3; ++k) c.delta_place.push_back(float(d2[k] - d1[k]));
      }
    }
    children.push_back(std::move(c));
  }
  // Rebuild on the backend by compaction (SplatCompactOp): flags n survivors then n children, their exclusive scan,
  // so the survivors keep their order and the children (copies of their parents after the parent's change, split
  // halves moved by delta_place) follow in their parents' order; new Gaussians start with zero Adam moments.
  std::vector<uint32_t> flags(2 * size_t(n), 0);
  for (int i = 0; i < n; ++i) flags[i] = keep[i] ? 1u : 0u;
  for (const Child& c : children) flags[size_t(n) + c.parent] = 1u;
  const int m = static_cast<int>(std::count(flags.begin(), flags.end(), 1u));
  Tensor flag_words = be->tensor_u32(flags), offsets = be->tensor(2 * size_t(n) + 1);
  be->splat_scan(SplatScanOp{2 * static_cast<uint32_t>(n)}, flag_words, nullptr, offsets);
  const std::string place = bound ? "bary" : "means";
  auto compact = [&](const std::vector<float>& rows, int cols, bool zero_children, const std::vector<float>* delta) {
    SplatCompactOp op;
    op.n = static_cast<uint32_t>(n), op.cols = static_cast<uint32_t>(cols), op.rows_out = static_cast<uint32_t>(m);
    op.zero_children = zero_children;
    Tensor src = be->tensor(rows), dst = be->tensor(size_t(m) * cols);
    if (delta) {
      const Tensor d = be->tensor(*delta);
      be->splat_compact(op, src, flag_words, offsets, &d, dst);
    } else {
      be->splat_compact(op, src, flag_words, offsets, nullptr, dst);
    }
    return be->read(dst);
  };
  for (Field& f : fields) {
    // A child's move: −0 where it has none (x + −0 = x, so clones and survivors' bytes are their parents').
    std::vector<float> delta;
    if (f.name == place) {
      delta.assign(f.value.size(), -0.0f);
      for (const Child& c : children)
        for (size_t k = 0; k < c.delta_place.size(); ++k) delta[size_t(c.parent) * f.cols + k] = c.delta_place[k];
    }
    f.value = compact(f.value, f.cols, false, delta.empty() ? nullptr : &delta);
    f.m = compact(f.m, f.cols, true, nullptr);
    f.v = compact(f.v, f.cols, true, nullptr);
  }
  if (bound) {
    // Face ids travel as floats (exact below 2^24; the checkpoint stores them so too).
    const std::vector<float> faces = compact(std::vector<float>(face.begin(), face.end()), 1, false, nullptr);
    face.assign(faces.begin(), faces.end());
  }
  n = m;
  grad_accum.assign(n, 0.0f);
  grad_count.assign(n, 0.0f);
}

void SplatTrainer::save(const std::string& path) const {
  const State& s = *s_;
  io::SafetensorsFile file;
  const uint64_t n = static_cast<uint64_t>(s.n);
  if (s.bound) {
    io::NamedTensor t{{n}, std::vector<float>(s.face.begin(), s.face.end())};
    file.tensors["face"] = std::move(t);
  }
  for (const Field& f : s.fields) {
    const std::vector<uint64_t> shape{n, static_cast<uint64_t>(f.cols)};
    file.tensors[f.name] = {shape, f.value};
    file.tensors["adam_m." + f.name] = {shape, f.m};
    file.tensors["adam_v." + f.name] = {shape, f.v};
  }
  file.tensors["densify.grad"] = {{n}, s.grad_accum};
  file.tensors["densify.count"] = {{n}, s.grad_count};
  auto& md = file.metadata;
  md["format"] = kFormat;
  md["kind"] = s.bound ? "gaussianrat" : "scene";
  md["iteration"] = std::to_string(s.iteration);
  md["adam_step"] = std::to_string(s.adam_step);
  md["pose_dim"] = std::to_string(s.pose_dim());
  md["sh_degree"] = s.has_sh1() ? "1" : "0";
  md["mesh.vertices"] = std::to_string(s.vertices);
  md["mesh.faces"] = std::to_string(s.F.rows());
  md["mesh.hash"] = std::to_string(s.bound ? faces_hash(s.F) : 0);
  md["seed"] = std::to_string(s.opt.seed);
  {
    char buf[96];
    std::snprintf(buf, sizeof buf, "%.9g %.9g %.9g", s.opt.render.background[0], s.opt.render.background[1],
                  s.opt.render.background[2]);
    md["background"] = buf;
  }
  io::write_safetensors(path, file);
}

namespace {

long meta_int(const io::SafetensorsFile& f, const std::string& path, const std::string& key) {
  auto it = f.metadata.find(key);
  if (it == f.metadata.end()) throw InputError(path + ": metadata field " + key + " is missing");
  try {
    size_t used = 0;
    const long v = std::stol(it->second, &used);
    if (used != it->second.size()) throw std::invalid_argument(key);
    return v;
  } catch (const std::exception&) {
    throw InputError(path + ": metadata field " + key + " is not an integer");
  }
}

const io::NamedTensor& tensor_of(const io::SafetensorsFile& f, const std::string& path, const std::string& name,
                                 uint64_t n, uint64_t cols, bool matrix = true) {
  auto it = f.tensors.find(name);
  if (it == f.tensors.end()) throw InputError(path + ": tensor " + name + " is missing");
  const auto& sh = it->second.shape;
  const bool ok = matrix ? (sh.size() == 2 && sh[0] == n && sh[1] == cols) : (sh.size() == 1 && sh[0] == n);
  if (!ok) throw InputError(path + ": tensor " + name + " has the wrong shape");
  for (float v : it->second.data)
    if (!std::isfinite(v)) throw InputError(path + ": tensor " + name + " has a value that is not finite");
  return it->second;
}

std::unique_ptr<SplatTrainer::State> state_from(const std::string& path, bool with_optimiser, std::uint64_t& mesh_hash) {
  const io::SafetensorsFile f = io::read_safetensors(path);
  auto fmt = f.metadata.find("format");
  if (fmt == f.metadata.end() || fmt->second != kFormat)
    throw InputError(path + ": not a ratbody Gaussians file (metadata format is not " + std::string(kFormat) + ")");
  auto kind = f.metadata.find("kind");
  if (kind == f.metadata.end() || (kind->second != "gaussianrat" && kind->second != "scene"))
    throw InputError(path + ": metadata field kind must be gaussianrat or scene");
  auto s = std::make_unique<SplatTrainer::State>();
  s->bound = kind->second == "gaussianrat";
  s->iteration = static_cast<int>(meta_int(f, path, "iteration"));
  s->adam_step = static_cast<std::uint32_t>(meta_int(f, path, "adam_step"));
  s->vertices = static_cast<int>(meta_int(f, path, "mesh.vertices"));
  const long faces = meta_int(f, path, "mesh.faces");
  const long pose_dim = meta_int(f, path, "pose_dim");
  // Files written before SH colour have no sh_degree: degree 0.
  const long sh_degree = f.metadata.count("sh_degree") ? meta_int(f, path, "sh_degree") : 0;
  if (sh_degree != 0 && sh_degree != 1) throw InputError(path + ": metadata field sh_degree must be 0 or 1");
  auto dens = f.tensors.find("densify.grad");
  if (dens == f.tensors.end() || dens->second.shape.size() != 1) throw InputError(path + ": tensor densify.grad is missing");
  const uint64_t n = dens->second.shape[0];
  s->n = static_cast<int>(n);
  if (s->n <= 0) throw InputError(path + ": holds no Gaussians");
  std::vector<std::pair<std::string, int>> names;
  if (s->bound) {
    const auto& face = tensor_of(f, path, "face", n, 1, false);
    for (float v : face.data) {
      if (v != std::floor(v) || v < 0 || v >= faces)
        throw InputError(path + ": tensor face holds an id outside the mesh's " + std::to_string(faces) + " faces");
      s->face.push_back(static_cast<int>(v));
    }
    names = {{"bary", 3}, {"offset", 1}};
    if (pose_dim) names.push_back({"pose_weights", static_cast<int>(pose_dim)});
  } else {
    names = {{"means", 3}};
  }
  for (auto x : std::vector<std::pair<std::string, int>>{{"log_scale", 3}, {"rotation", 4}, {"opacity", 1}, {"colour", 3}})
    names.push_back(x);
  if (sh_degree == 1) names.push_back({"sh1", 9});
  for (const auto& [name, cols] : names) {
    Field fl;
    fl.name = name;
    fl.cols = cols;
    fl.place = name == "bary" || name == "offset" || name == "means";
    fl.value = tensor_of(f, path, name, n, cols).data;
    if (with_optimiser) {
      fl.m = tensor_of(f, path, "adam_m." + name, n, cols).data;
      fl.v = tensor_of(f, path, "adam_v." + name, n, cols).data;
    }
    s->fields.push_back(std::move(fl));
  }
  s->grad_accum = tensor_of(f, path, "densify.grad", n, 1, false).data;
  s->grad_count = tensor_of(f, path, "densify.count", n, 1, false).data;
  try {
    s->opt.seed = f.metadata.count("seed") ? std::stoull(f.metadata.at("seed")) : 1;
  } catch (const std::exception&) {
    throw InputError(path + ": metadata field seed is not an integer");
  }
  if (auto bg = f.metadata.find("background"); bg != f.metadata.end()) {
    std::istringstream in(bg->second);
    auto& b = s->opt.render.background;
    if (!(in >> b[0] >> b[1] >> b[2])) throw InputError(path + ": metadata field background is not three numbers");
  }
  s->F.resize(faces, 3);  // the shape only; the caller checks the real faces against mesh_hash and sets them
  auto h = f.metadata.find("mesh.hash");
  if (h == f.metadata.end()) throw InputError(path + ": metadata field mesh.hash is missing");
  try {
    mesh_hash = std::stoull(h->second);
  } catch (const std::exception&) {
    throw InputError(path + ": metadata field mesh.hash is not an integer");
  }
  return s;
}

}  // namespace

SplatTrainer SplatTrainer::resume(Backend& be, const std::string& path, const Eigen::MatrixXi& F,
                                  const SplatTrainOptions& options) {
  check_options(options);
  std::uint64_t hash = 0;
  auto s = state_from(path, true, hash);
  s->be = &be;
  const std::uint64_t seed = s->opt.seed;  // the run's own seed and background: what it was trained with
  const auto background = s->opt.render.background;
  s->opt = options;
  s->opt.seed = seed;
  s->opt.render.background = background;
  if (s->bound) {
    if (F.rows() != s->F.rows() || faces_hash(F) != hash)
      throw InputError(path + ": the Gaussians were trained on another surface (" + std::to_string(s->F.rows()) +
                       " faces) than this model's (" + std::to_string(F.rows()) + " faces)");
    s->F = F;
  } else {
    s->F.resize(0, 3);
  }
  return SplatTrainer(std::move(s));
}

SplatModel load_splat_model(const std::string& path) {
  std::uint64_t hash = 0;
  auto s = state_from(path, false, hash);
  SplatModel m;
  m.bound = s->bound;
  m.mesh_vertices = s->vertices;
  m.mesh_faces = static_cast<int>(s->F.rows());
  m.mesh_hash = hash;
  m.iteration = s->iteration;
  m.background = s->opt.render.background;
  if (m.bound) m.gaussians = s->bound_gaussians();
  else m.free = s->free_gaussians();
  return m;
}

WorldGaussians SplatModel::world(const Eigen::MatrixXi& F, const SplatFrame& frame) const {
  if (!bound) return free_world(free);
  if (F.rows() != mesh_faces || faces_hash(F) != mesh_hash)
    throw InputError("the Gaussians were trained on another surface (" + std::to_string(mesh_faces) +
                     " faces) than this model's (" + std::to_string(F.rows()) + " faces)");
  return bind(frame.vertices, F, gaussians, frame.pose);
}

std::vector<float> render_image(Backend& be, const PinholeCamera& camera, const WorldGaussians& w,
                                const RenderOptions& options) {
  const GaussiansWorld g = upload(be, w);
  const RenderOutput out = render(be, camera, g, options);
  return be.read(out.image);
}

RenderedView render_view(Backend& be, const PinholeCamera& camera, const WorldGaussians& w, const RenderOptions& options,
                         bool with_depth) {
  RenderedView r;
  const GaussiansWorld g = upload(be, w);
  const RenderOutput out = render(be, camera, g, options);
  r.rgb = be.read(out.image);
  r.alpha = be.read(out.final_T);
  for (float& a : r.alpha) a = 1.0f - a;
  if (!with_depth) return r;
  WorldGaussians zw = w;
  for (int i = 0; i < w.size(); ++i) {
    double z = camera.t[2];
    for (int k = 0; k < 3; ++k) z += camera.R[6 + k] * w.means(i, k);
    zw.colour.row(i).setConstant(z);
  }
  zw.sh1.resize(0, 0);  // the depth pass carries z as a plain colour
  RenderOptions black = options;
  black.background = {0, 0, 0};
  const GaussiansWorld gz = upload(be, zw);
  const std::vector<float> acc = be.read(render(be, camera, gz, black).image);
  r.depth.resize(r.alpha.size());
  for (size_t p = 0; p < r.alpha.size(); ++p) r.depth[p] = r.alpha[p] >= 1.0f / 255 ? acc[3 * p] / r.alpha[p] : 0.0f;
  return r;
}

double psnr(const std::vector<float>& image, const std::vector<float>& target, int width, int height, Box box) {
  if (image.size() != size_t(width) * height * 3 || target.size() != image.size())
    throw InputError("psnr: images of different sizes");
  if (box.empty()) box = {0, 0, width, height};
  double se = 0;
  long count = 0;
  for (int y = std::max(0, box.y0); y < std::min(height, box.y1); ++y)
    for (int x = std::max(0, box.x0); x < std::min(width, box.x1); ++x)
      for (int c = 0; c < 3; ++c) {
        const size_t i = (size_t(y) * width + x) * 3 + c;
        const double d = double(std::clamp(image[i], 0.0f, 1.0f)) - target[i];
        se += d * d, ++count;
      }
  const double mse = se / std::max<long>(count, 1);
  return mse > 0 ? 10 * std::log10(1 / mse) : 100.0;
}

double ssim(Backend& be, const std::vector<float>& image, const std::vector<float>& target, int width, int height,
            Box box) {
  if (image.size() != size_t(width) * height * 3 || target.size() != image.size())
    throw InputError("ssim: images of different sizes");
  if (box.empty()) box = {0, 0, width, height};
  box.x0 = std::max(0, box.x0), box.y0 = std::max(0, box.y0);
  box.x1 = std::min(width, box.x1), box.y1 = std::min(height, box.y1);
  const int bw = box.x1 - box.x0, bh = box.y1 - box.y0;
  std::vector<float> a(size_t(bw) * bh * 3), b(a.size());
  for (int y = 0; y < bh; ++y)
    for (int x = 0; x < bw; ++x)
      for (int c = 0; c < 3; ++c) {
        const size_t from = (size_t(y + box.y0) * width + x + box.x0) * 3 + c, to = (size_t(y) * bw + x) * 3 + c;
        a[to] = std::clamp(image[from], 0.0f, 1.0f), b[to] = target[from];
      }
  const Tensor ta = be.tensor(a), tb = be.tensor(b);
  return ssim_loss(be, static_cast<uint32_t>(bw), static_cast<uint32_t>(bh), ta, tb).ssim;
}

Box mask_box(const std::vector<float>& mask, int width, int height, int margin) {
  Box b{width, height, 0, 0};
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      if (mask[size_t(y) * width + x] > 0) b.x0 = std::min(b.x0, x), b.y0 = std::min(b.y0, y), b.x1 = std::max(b.x1, x + 1), b.y1 = std::max(b.y1, y + 1);
  if (b.empty()) return {};
  return {std::max(0, b.x0 - margin), std::max(0, b.y0 - margin), std::min(width, b.x1 + margin),
          std::min(height, b.y1 + margin)};
}

}  // namespace ratbody::splat

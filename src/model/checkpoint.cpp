#include "ratbody/model/checkpoint.hpp"

#include <cmath>
#include <nlohmann/json.hpp>

#include "ratbody/error.hpp"
#include "ratbody/io/safetensors.hpp"

namespace ratbody::model {
namespace {
using nlohmann::json;

io::NamedTensor matrix_tensor(const Eigen::MatrixXd& m) {
  io::NamedTensor t;
  t.shape = {uint64_t(m.rows()), uint64_t(m.cols())};
  for (Eigen::Index i = 0; i < m.rows(); ++i)
    for (Eigen::Index j = 0; j < m.cols(); ++j) t.data.push_back(float(m(i, j)));
  return t;
}
io::NamedTensor vector_tensor(const Eigen::VectorXd& v) {
  io::NamedTensor t;
  t.shape = {uint64_t(v.size())};
  for (Eigen::Index i = 0; i < v.size(); ++i) t.data.push_back(float(v(i)));
  return t;
}
io::NamedTensor places_tensor(const std::vector<geom::SurfacePoint>& p) {
  Eigen::MatrixXd m(static_cast<Eigen::Index>(p.size()), 4);
  for (size_t i = 0; i < p.size(); ++i) m.row(i) << p[i].face, p[i].bary.x(), p[i].bary.y(), p[i].bary.z();
  return matrix_tensor(m);
}

// Strict access to the loaded file: every missing or mis-shaped field is named.
struct Reader {
  const std::string& path;
  const io::SafetensorsFile& f;
  [[noreturn]] void fail(const std::string& what) const { throw InputError(path + ": " + what); }
  const io::NamedTensor& tensor(const std::string& name, std::vector<uint64_t> shape) const {
    auto it = f.tensors.find(name);
    if (it == f.tensors.end()) fail("missing tensor \"" + name + "\"");
    if (it->second.shape != shape) {
      std::string s;
      for (auto d : shape) {  // appended piece by piece: GCC 12 misreads "," + to_string(d) as overlapping (-Wrestrict)
        if (!s.empty()) s += ',';
        s += std::to_string(d);
      }
      fail("tensor \"" + name + "\" must have shape [" + s + "]");
    }
    return it->second;
  }
  Eigen::MatrixXd matrix(const std::string& name, uint64_t rows, uint64_t cols) const {
    const auto& t = tensor(name, {rows, cols});
    Eigen::MatrixXd m(rows, cols);
    for (uint64_t i = 0; i < rows; ++i)
      for (uint64_t j = 0; j < cols; ++j) m(i, j) = t.data[i * cols + j];
    return m;
  }
  Eigen::VectorXd vector(const std::string& name, uint64_t n) const {
    const auto& t = tensor(name, {n});
    Eigen::VectorXd v(n);
    for (uint64_t i = 0; i < n; ++i) v(i) = t.data[i];
    return v;
  }
  const std::string& meta(const std::string& key) const {
    auto it = f.metadata.find(key);
    if (it == f.metadata.end()) fail("missing __metadata__ field \"" + key + "\"");
    return it->second;
  }
  json meta_json(const std::string& key) const {
    try {
      return json::parse(meta(key));
    } catch (const json::exception& e) {
      fail("__metadata__ field \"" + key + "\" is not JSON: " + e.what());
    }
  }
  std::vector<std::string> names(const std::string& key) const {
    json j = meta_json(key);
    if (!j.is_array()) fail("__metadata__ field \"" + key + "\" must be a JSON array of strings");
    std::vector<std::string> out;
    for (const auto& s : j) {
      if (!s.is_string()) fail("__metadata__ field \"" + key + "\" must be a JSON array of strings");
      out.push_back(s.get<std::string>());
    }
    return out;
  }
  std::vector<geom::SurfacePoint> places(const std::string& name, uint64_t n, int faces) const {
    const Eigen::MatrixXd m = matrix(name, n, 4);
    std::vector<geom::SurfacePoint> p(n);
    for (uint64_t i = 0; i < n; ++i) {
      const double face = m(i, 0);
      if (face != std::floor(face) || face < 0 || face >= faces) fail(name + " row " + std::to_string(i) + ": face index out of range");
      p[i] = {int(face), Eigen::Vector3d(m(i, 1), m(i, 2), m(i, 3))};
    }
    return p;
  }
};

}  // namespace

void save_checkpoint(const std::string& path, RatBodyFormer& model, const TrainingState* state) {
  const CanonicalModel& cm = model.canonical();
  const auto& nc = model.config().network;
  io::SafetensorsFile f;
  auto params = model.network().parameters();
  for (const auto& p : params) {
    io::NamedTensor t;
    t.shape = {uint64_t(p.value->size())};
    t.data = model.backend().read(*p.value);
    f.tensors[p.name] = std::move(t);
  }
  f.tensors["canonical.vertices"] = matrix_tensor(cm.surface.V);
  f.tensors["canonical.faces"] = matrix_tensor(cm.surface.F.cast<double>());
  f.tensors["canonical.keypoint_places"] = places_tensor(cm.keypoint_places);
  f.tensors["canonical.point_places"] = places_tensor(cm.point_places);
  json rats = json::array();
  for (size_t r = 0; r < cm.rats.size(); ++r) {
    const std::string p = "rat." + std::to_string(r) + ".";
    f.tensors[p + "c_p"] = vector_tensor(cm.rats[r].c_p);
    f.tensors[p + "t_p"] = matrix_tensor(cm.rats[r].t_p);
    f.tensors[p + "c_b"] = vector_tensor(cm.rats[r].c_b);
    f.tensors[p + "t_b"] = matrix_tensor(cm.rats[r].t_b);
    if (cm.rats[r].size > 0) f.tensors[p + "size"] = vector_tensor(Eigen::VectorXd::Constant(1, cm.rats[r].size));
    rats.push_back(cm.rats[r].individual);
  }
  if (const auto& rg = model.ridge()) {  // the ridge initial guess (RatBodyFormer::set_ridge)
    const auto D = static_cast<Eigen::Index>(rg->feature_mean().size());
    Eigen::MatrixXd w(3 * rg->N(), D), fitted(rg->N(), 1);
    for (int j = 0; j < rg->N(); ++j) w.middleRows(3 * j, 3) = rg->weights()[static_cast<size_t>(j)], fitted(j, 0) = rg->has_point(j);
    f.tensors["ridge.mean"] = vector_tensor(rg->feature_mean());
    f.tensors["ridge.std"] = vector_tensor(rg->feature_std());
    f.tensors["ridge.weights"] = matrix_tensor(w);
    f.tensors["ridge.bias"] = matrix_tensor(rg->bias());
    f.tensors["ridge.fitted"] = matrix_tensor(fitted);
    f.metadata["initial_guess"] = json{{"kind", "ridge"}, {"lambda", rg->lambda()}}.dump();
  }
  if (const auto& g = model.novelty_gate()) {  // the novelty gate (RatBodyFormer::set_novelty_gate)
    const uint64_t M = static_cast<uint64_t>(g->novelty.reference_frames()), K = static_cast<uint64_t>(cm.K());
    PoseNovelty::Stored st = g->novelty.stored();
    f.tensors["novelty.poses"] = {{M, K, 3}, std::move(st.poses)};
    f.tensors["novelty.observed"] = {{M, K}, std::move(st.observed)};
    f.metadata["novelty_gate"] =
        json{{"limit_mm", g->limit_mm}, {"full_fraction", g->full_fraction}, {"limit_from", g->limit_from}}.dump();
  }
  f.metadata["format"] = "ratbody-model";
  f.metadata["version"] = "1";
  f.metadata["config"] = json{{"d", nc.d}, {"heads", nc.heads}, {"hidden", nc.hidden}, {"encoder_layers", nc.encoder_layers},
                              {"decoder_layers", nc.decoder_layers}, {"seed", nc.seed},
                              {"eigenfunctions", cm.encoding.eigenfunctions}, {"frequencies", cm.encoding.frequencies},
                              {"arap_iterations", model.config().arap_iterations}, {"rotate", model.config().rotate}}
                             .dump();
  f.metadata["keypoint_names"] = json(cm.keypoint_names).dump();
  f.metadata["point_names"] = json(cm.point_names).dump();
  f.metadata["rats"] = rats.dump();
  char unit[32];
  std::snprintf(unit, sizeof unit, "%.17g", cm.unit_mm);
  f.metadata["unit_mm"] = unit;
  f.metadata["normalisation"] =
      "x_model = R_z(-theta) (x_world - o) / unit_mm + q; theta: heading from the keypoints (docs/model.md), "
      "o: centroid of the observed keypoints, q: centroid of the same keypoints' canonical places";
  if (state) {
    if (state->adam_m.size() != params.size() || state->adam_v.size() != params.size())
      throw std::invalid_argument("checkpoint: optimiser state does not match the parameters");
    for (size_t i = 0; i < params.size(); ++i) {
      f.tensors["adam.m." + params[i].name] = {{uint64_t(state->adam_m[i].size())}, state->adam_m[i]};
      f.tensors["adam.v." + params[i].name] = {{uint64_t(state->adam_v[i].size())}, state->adam_v[i]};
    }
    if (state->averaged > 0) {
      if (state->weight_sum.size() != params.size())
        throw std::invalid_argument("checkpoint: weight sums do not match the parameters");
      for (size_t i = 0; i < params.size(); ++i)
        f.tensors["average.sum." + params[i].name] = {{uint64_t(state->weight_sum[i].size())}, state->weight_sum[i]};
    }
    char best[32];
    std::snprintf(best, sizeof best, "%.17g", state->best_val_mm);
    f.metadata["training"] = json{{"epoch", state->epoch}, {"steps", state->steps}, {"best_val_mm", std::string(best)},
                                  {"best_epoch", state->best_epoch}, {"options", state->options_json},
                                  {"averaged", state->averaged}}
                                 .dump();
  }
  io::write_safetensors(path, f);
}

std::unique_ptr<RatBodyFormer> load_checkpoint(const std::string& path, Backend& be, TrainingState* state) {
  return load_checkpoint(io::read_safetensors(path), path, be, state);
}

std::unique_ptr<RatBodyFormer> load_checkpoint(const io::SafetensorsFile& f, const std::string& path, Backend& be,
                                               TrainingState* state) {
  const Reader r{path, f};
  if (r.meta("format") != "ratbody-model") r.fail("__metadata__ \"format\" must be \"ratbody-model\"");
  if (r.meta("version") != "1") r.fail("__metadata__ \"version\" " + r.meta("version") + " is not supported (1)");
  const json c = r.meta_json("config");
  ModelConfig mc;
  auto get = [&](const char* key) -> uint32_t {
    if (!c.contains(key) || !c[key].is_number_unsigned()) r.fail("config." + std::string(key) + " must be a non-negative integer");
    return c[key].get<uint32_t>();
  };
  mc.network.d = get("d"), mc.network.heads = get("heads"), mc.network.hidden = get("hidden");
  mc.network.encoder_layers = get("encoder_layers"), mc.network.decoder_layers = get("decoder_layers");
  mc.network.seed = get("seed");
  mc.arap_iterations = static_cast<int>(get("arap_iterations"));
  if (!c.contains("rotate") || !c["rotate"].is_boolean()) r.fail("config.rotate must be true or false");
  mc.rotate = c["rotate"].get<bool>();
  CanonicalModel cm;
  cm.encoding.eigenfunctions = static_cast<int>(get("eigenfunctions"));
  cm.encoding.frequencies = static_cast<int>(get("frequencies"));
  cm.keypoint_names = r.names("keypoint_names");
  cm.point_names = r.names("point_names");
  const auto rats = r.names("rats");
  try {
    cm.unit_mm = std::stod(r.meta("unit_mm"));
  } catch (const std::exception&) {
    r.fail("__metadata__ \"unit_mm\" must be a number");
  }
  if (!(cm.unit_mm > 0)) r.fail("__metadata__ \"unit_mm\" must be positive");
  const auto vt = f.tensors.find("canonical.vertices");
  const auto ft = f.tensors.find("canonical.faces");
  if (vt == f.tensors.end() || vt->second.shape.size() != 2) r.fail("missing tensor \"canonical.vertices\" [n,3]");
  if (ft == f.tensors.end() || ft->second.shape.size() != 2) r.fail("missing tensor \"canonical.faces\" [m,3]");
  cm.surface.V = r.matrix("canonical.vertices", vt->second.shape[0], 3);
  const Eigen::MatrixXd Fd = r.matrix("canonical.faces", ft->second.shape[0], 3);
  cm.surface.F = Fd.cast<int>();
  if ((cm.surface.F.cast<double>() - Fd).cwiseAbs().maxCoeff() != 0) r.fail("canonical.faces must hold integers");
  geom::validate_mesh(cm.surface, path + ": canonical surface");
  const uint64_t K = cm.keypoint_names.size(), N = cm.point_names.size();
  cm.keypoint_places = r.places("canonical.keypoint_places", K, cm.surface.num_faces());
  cm.point_places = r.places("canonical.point_places", N, cm.surface.num_faces());
  for (size_t i = 0; i < rats.size(); ++i) {
    const std::string p = "rat." + std::to_string(i) + ".";
    cm.rats.push_back({rats[i], r.vector(p + "c_p", K), r.matrix(p + "t_p", K, 3), r.vector(p + "c_b", N),
                       r.matrix(p + "t_b", N, 3)});
    if (f.tensors.count(p + "size")) {  // absent in checkpoints from before it was kept
      cm.rats.back().size = r.vector(p + "size", 1)(0);
      if (!(cm.rats.back().size > 0 && std::isfinite(cm.rats.back().size))) r.fail("tensor \"" + p + "size\" must be positive");
    }
  }
  cm.derive();
  // The ridge initial guess, where the model was trained with one (absent: ARAP).
  std::optional<RidgeBaseline> ridge;
  if (f.metadata.count("initial_guess")) {
    const json g = r.meta_json("initial_guess");
    if (!g.contains("kind") || g["kind"] != "ridge" || !g.contains("lambda") || !g["lambda"].is_number())
      r.fail("__metadata__ \"initial_guess\" must be {\"kind\": \"ridge\", \"lambda\": number}");
    const uint64_t D = 3 * K;
    const Eigen::MatrixXd w = r.matrix("ridge.weights", 3 * N, D), fitted = r.matrix("ridge.fitted", N, 1);
    std::vector<Eigen::MatrixXd> weights;
    std::vector<bool> has;
    for (uint64_t j = 0; j < N; ++j) weights.push_back(w.middleRows(3 * j, 3)), has.push_back(fitted(j, 0) != 0);
    try {
      ridge = RidgeBaseline::from_parts(cm.keypoint_names, r.vector("ridge.mean", D), r.vector("ridge.std", D), std::move(weights),
                                        r.matrix("ridge.bias", N, 3), std::move(has), g["lambda"].get<double>());
    } catch (const InputError& e) {
      r.fail(std::string("the ridge initial guess: ") + e.what());
    }
  }
  // The novelty gate, in models trained since it was added (absent: none; eval fits one from the split).
  std::optional<NoveltyGate> gate;
  if (f.metadata.count("novelty_gate")) {
    const json g = r.meta_json("novelty_gate");
    if (!g.contains("limit_mm") || !g["limit_mm"].is_number() || !g.contains("full_fraction") || !g["full_fraction"].is_number() ||
        !g.contains("limit_from") || !g["limit_from"].is_string())
      r.fail("__metadata__ \"novelty_gate\" must be {\"limit_mm\": number, \"full_fraction\": number, \"limit_from\": string}");
    const auto it = f.tensors.find("novelty.poses");
    if (it == f.tensors.end() || it->second.shape.size() != 3 || it->second.shape[1] != K || it->second.shape[2] != 3)
      r.fail("tensor \"novelty.poses\" must have shape [frames," + std::to_string(K) + ",3]");
    const io::NamedTensor& observed = r.tensor("novelty.observed", {it->second.shape[0], K});
    gate.emplace();
    gate->limit_mm = g["limit_mm"].get<double>();
    gate->full_fraction = g["full_fraction"].get<double>();
    gate->limit_from = g["limit_from"].get<std::string>();
    if (!(gate->limit_mm > 0 && std::isfinite(gate->limit_mm)) || !(gate->full_fraction >= 0 && gate->full_fraction < 1))
      r.fail("__metadata__ \"novelty_gate\": limit_mm must be positive and full_fraction in [0, 1)");
    try {
      gate->novelty = PoseNovelty::from_stored(cm.keypoint_names, {it->second.data, observed.data});
    } catch (const InputError& e) {
      r.fail(std::string("the novelty gate: ") + e.what());
    }
  }
  auto model = std::make_unique<RatBodyFormer>(be, std::move(cm), mc);
  model->set_ridge(std::move(ridge));
  model->set_novelty_gate(std::move(gate));
  auto params = model->network().parameters();
  for (const auto& p : params) be.write(*p.value, r.tensor(p.name, {uint64_t(p.value->size())}).data);
  if (state) {
    const json t = r.meta_json("training");
    try {
      state->epoch = t.at("epoch").get<int>();
      state->steps = t.at("steps").get<uint32_t>();
      state->best_val_mm = std::stod(t.at("best_val_mm").get<std::string>());
      state->best_epoch = t.at("best_epoch").get<int>();
      state->options_json = t.at("options").get<std::string>();
      state->averaged = t.contains("averaged") ? t.at("averaged").get<int>() : 0;  // absent in older checkpoints
    } catch (const std::exception& e) {
      r.fail(std::string("__metadata__ \"training\" is malformed: ") + e.what());
    }
    state->adam_m.clear(), state->adam_v.clear();
    for (const auto& p : params) {
      state->adam_m.push_back(r.tensor("adam.m." + p.name, {uint64_t(p.value->size())}).data);
      state->adam_v.push_back(r.tensor("adam.v." + p.name, {uint64_t(p.value->size())}).data);
    }
    state->weight_sum.clear();
    if (state->averaged < 0) r.fail("__metadata__ \"training\".averaged must be >= 0");
    if (state->averaged > 0)
      for (const auto& p : params)
        state->weight_sum.push_back(r.tensor("average.sum." + p.name, {uint64_t(p.value->size())}).data);
  }
  return model;
}

}  // namespace ratbody::model

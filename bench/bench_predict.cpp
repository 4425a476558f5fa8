// Throughput of predict on a long session (issue 19, item 7): frames per second for surface points alone and with
// dense meshes, where the time goes, and the peak memory, on the ref and vk backends.
//   ratbody_bench --benchmark_filter=predict_session
//
// The session: the DANNCE fixture (../shared/fixtures/dannce/save_data_AVG.mat through assets/maps/dannce_mouse22.json)
// repeated to the benchmark's frame count and written once as an Anipose CSV (frames numbered 0, 1, ...), the format
// most labs bring; read back with io::read_keypoints as `ratbody predict --keypoints` reads it. A rat new to the model
// (as every lab's rat is): new-rat parameters from all its frames, each point in the guise of the met rat that carries
// its bead (the CLI's default). Then model::predict_sequence, the function `ratbody predict` and the Python module
// call, in chunks of the row's size (the CLI's 256, or 1 and 64 to see what the chunk costs), each chunk's files
// written by the sink (surface CSV, HDF5, one point-cloud PLY per frame, with meshes one mesh PLY per frame) into a
// scratch folder and deleted again, so that 54,000 frames need no 15 GB of disk. (`ratbody predict` itself writes one
// surface.csv / .h5 a chunk at a time, io::SurfaceStreamWriter; the benchmark writes a file per chunk instead.)
//
// Counters (seconds over the whole session): read (the keypoint file and the sequence), guess (prepare: the ARAP
// initial guess of every frame), network (predict_world), guises (predict_in_guises: prepare and network again per
// guise), dense (dense_surfaces: ARAP of the whole surface onto the predictions), write (the files); "guess" also
// holds the new rat's parameters and guises, made once before the first chunk (under 0.1 ms a frame); each also as process CPU seconds (NAME_cpu_s; all threads); fps = frames / wall time, fps_cpu = frames / CPU
// time; peak_rss_MB = the process's peak resident memory during the run (VmHWM, reset before it through
// /proc/self/clear_refs; ru_maxrss_MB is getrusage's, over the process's life).
//
// The model: $RATBODY_BENCH_MODEL, or else one made once by the built tool beside this binary (../ratbody): the
// default network (64 wide, 4 heads, 2 + 2 layers) trained 1 epoch on split D2-a (two rats, so a new rat is
// predicted in two guises) of 120 simulated frames, cached in predict_model/ beside the binary. Its weights do not
// change the cost; its size (points, vertices, met rats) does.
//
// Frames: $RATBODY_BENCH_PREDICT_FRAMES (54000 is the 15-minute 60 Hz session), else 1024. The cost per
// chunk is the same from chunk to chunk, so a shorter run extrapolates linearly.
#include <benchmark/benchmark.h>
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "bench/bench_context.hpp"
#include "ratbody/io/keypoints.hpp"
#include "ratbody/io/surface.hpp"
#include "ratbody/model/checkpoint.hpp"
#include "ratbody/model/predict_sequence.hpp"

using namespace ratbody;
namespace fs = std::filesystem;

namespace {

fs::path bench_dir() { return fs::read_symlink("/proc/self/exe").parent_path(); }
// The checkout (assets/maps) and ../shared beside it (the DANNCE fixture): this file's own path names them.
const fs::path kSource = fs::path(__FILE__).parent_path().parent_path();

int run(const std::string& command) {
  std::fflush(stdout);
  const int rc = std::system(command.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

const std::string& model_path() {
  static const std::string path = [] {
    if (const char* env = std::getenv("RATBODY_BENCH_MODEL")) return std::string(env);
    const fs::path dir = bench_dir() / "predict_model", model = dir / "model.safetensors";
    if (fs::exists(model)) return model.string();
    const std::string cli = (bench_dir().parent_path() / "ratbody").string();
    if (!fs::exists(cli)) throw std::runtime_error("bench_predict: no $RATBODY_BENCH_MODEL and no built tool at " + cli);
    fs::remove_all(dir);
    const std::string log = " > " + (dir / "make.log").string() + " 2>&1";
    fs::create_directories(dir);
    if (run(cli + " simulate --out " + (dir / "data").string() + " --frames 120" + log) != 0 ||
        run(cli + " train --data " + (dir / "data").string() + " --split D2-a --epochs 1 --out " + (dir / "model.tmp").string() + log) != 0)
      throw std::runtime_error("bench_predict: making the model failed, see " + (dir / "make.log").string());
    fs::rename(dir / "model.tmp", model);
    return model.string();
  }();
  return path;
}

// The session's keypoint file: the DANNCE fixture's frames over and over, frames 0 .. F-1, as an Anipose CSV
// whose parts carry the model's names (so it needs no map).
std::string session_file(size_t F) {
  const fs::path path = fs::temp_directory_path() / ("ratbody_bench_predict_" + std::to_string(F) + ".csv");
  if (fs::exists(path)) return path.string();
  const io::KeypointTrack src = io::read_keypoints((kSource / "../shared/fixtures/dannce/save_data_AVG.mat").string(),
                                                   io::KeypointFormat::dannce,
                                                   io::read_keypoint_map((kSource / "assets/maps/dannce_mouse22.json").string()));
  const fs::path tmp = path.string() + ".tmp";
  {
    std::ofstream os(tmp);
    for (const auto& k : src.keypoint_names) os << k << "_x," << k << "_y," << k << "_z," << k << "_score,";
    os << "fnum\n";
    char buf[64];
    for (size_t f = 0; f < F; ++f) {
      const size_t s = f % src.num_frames();
      for (size_t k = 0; k < src.num_keypoints(); ++k) {
        const float* p = src.point(s, k);
        if (src.is_observed(s, k)) std::snprintf(buf, sizeof buf, "%.9g,%.9g,%.9g,1,", p[0], p[1], p[2]);
        else std::snprintf(buf, sizeof buf, ",,,0,");
        os << buf;
      }
      os << f << "\n";
    }
    if (!os) throw std::runtime_error("bench_predict: cannot write " + tmp.string());
  }
  fs::rename(tmp, path);
  return path.string();
}

// Peak resident memory from now on (Linux: writing 5 to clear_refs resets VmHWM).
void reset_peak_rss() { std::ofstream("/proc/self/clear_refs") << "5"; }
double peak_rss_mb() {
  std::ifstream is("/proc/self/status");
  for (std::string line; std::getline(is, line);)
    if (line.rfind("VmHWM:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;
  return NAN;
}

// Wall and process CPU seconds (all threads, lavapipe's and OpenBLAS's included) per stage: on a shared machine the
// CPU time says what a stage costs, the wall time what a user waits.
struct Stopwatch {
  std::map<std::string, double> wall, cpu;
  std::chrono::steady_clock::time_point t = std::chrono::steady_clock::now();
  double c = bench::process_cpu_seconds();
  void lap(const std::string& stage) {
    const auto now = std::chrono::steady_clock::now();
    const double cn = bench::process_cpu_seconds();
    wall[stage] += std::chrono::duration<double>(now - t).count();
    cpu[stage] += cn - c;
    t = now, c = cn;
  }
  void restart() { t = std::chrono::steady_clock::now(), c = bench::process_cpu_seconds(); }
};

// The keypoint file as predict_session reads it: the model's keypoints by name, NaN where missing.
model::KeypointSequence sequence_of(const io::KeypointTrack& kp, const model::CanonicalModel& cm) {
  model::KeypointSequence seq;
  seq.frames = kp.frames;
  seq.xyz.assign(kp.num_frames() * cm.K() * 3, NAN);
  for (int k = 0; k < cm.K(); ++k) {
    const auto it = std::find(kp.keypoint_names.begin(), kp.keypoint_names.end(), cm.keypoint_names[k]);
    if (it == kp.keypoint_names.end()) throw std::runtime_error("bench_predict: the session has no keypoint " + cm.keypoint_names[k]);
    const size_t column = static_cast<size_t>(it - kp.keypoint_names.begin());
    for (size_t f = 0; f < kp.num_frames(); ++f)
      if (kp.is_observed(f, column))
        for (int c = 0; c < 3; ++c) seq.xyz[(f * cm.K() + k) * 3 + c] = kp.point(f, column)[c];
  }
  return seq;
}

void predict_session(benchmark::State& state, const char* backend, bool meshes, model::InitialGuessSolver solver) {
  const size_t F = static_cast<size_t>(state.range(0)), chunk_frames = static_cast<size_t>(state.range(1));
  const std::string input = session_file(F);
  auto be = bench::backend(backend);
  auto m = model::load_checkpoint(model_path(), *be);
  auto& cm = m->canonical();
  const fs::path scratch = fs::temp_directory_path() / "ratbody_bench_predict_out";
  std::vector<int> faces;
  for (int f = 0; f < cm.surface.num_faces(); ++f)
    for (int c = 0; c < 3; ++c) faces.push_back(cm.surface.F(f, c));
  std::vector<std::string> vertex_names;
  for (int v = 0; v < cm.surface.num_vertices(); ++v) vertex_names.push_back("v" + std::to_string(v));
  Stopwatch t;
  size_t predicted = 0;
  int guise_count = 0;
  double rss = 0;
  for (auto _ : state) {
    fs::remove_all(scratch);
    t = Stopwatch{};
    predicted = 0;
    reset_peak_rss();
    const auto start = std::chrono::steady_clock::now();
    const double cpu_start = bench::process_cpu_seconds();
    t.restart();
    io::KeypointReadOptions read;
    read.up = io::UpAxis::pos_z;  // stated, as --up +z: a short run's first frames are too few for the automatic check
    const io::KeypointTrack kp = io::read_keypoints(input, io::KeypointFormat::anipose, std::nullopt, read);
    const model::KeypointSequence seq = sequence_of(kp, cm);
    t.lap("read");
    model::SequenceOptions o;
    o.meshes = meshes;
    o.chunk_frames = chunk_frames;
    o.initial_guess = solver;
    o.stage_done = [&](const char* stage) { t.lap(stage); };
    size_t chunk = 0;
    const auto summary = model::predict_sequence({m.get()}, seq, o, [&](const model::SequenceChunk& c) {
      const size_t N = static_cast<size_t>(cm.N()), nv = vertex_names.size();
      io::SurfaceTrack s, ms;
      s.point_names = cm.point_names;
      ms.point_names = vertex_names;
      for (size_t k = 0; k < c.frames.size(); ++k) {
        if (!c.predicted[k]) continue;
        s.frames.push_back(c.frames[k]);
        s.xyz.insert(s.xyz.end(), c.points.begin() + static_cast<std::ptrdiff_t>(k * N * 3), c.points.begin() + static_cast<std::ptrdiff_t>((k + 1) * N * 3));
        if (meshes) {
          ms.frames.push_back(c.frames[k]);
          ms.xyz.insert(ms.xyz.end(), c.vertices.begin() + static_cast<std::ptrdiff_t>(k * nv * 3),
                        c.vertices.begin() + static_cast<std::ptrdiff_t>((k + 1) * nv * 3));
        }
      }
      if (s.frames.empty()) return;
      const fs::path dir = scratch / std::to_string(chunk++);
      fs::create_directories(dir);
      io::write_surface_csv((dir / "surface.csv").string(), s);
      io::write_surface_h5((dir / "surface.h5").string(), s);
      io::write_surface_ply_points((dir / "points").string(), "points", s);
      if (meshes) io::write_surface_ply_meshes((dir / "meshes").string(), "mesh", ms, faces);
      t.lap("write");
      predicted += s.frames.size();
      fs::remove_all(dir);  // not timed: keeps the disk bounded
      t.restart();
    });
    guise_count = summary.guises;
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    state.SetIterationTime(wall);
    t.wall["total"] += wall;
    t.cpu["total"] += bench::process_cpu_seconds() - cpu_start;
    rss = peak_rss_mb();
  }
  fs::remove_all(scratch);
  const double iterations = static_cast<double>(state.iterations());
  for (const auto& [name, seconds] : t.wall) state.counters[name + "_s"] = seconds / iterations;
  for (const auto& [name, seconds] : t.cpu) state.counters[name + "_cpu_s"] = seconds / iterations;
  state.counters["fps"] = static_cast<double>(F) * iterations / t.wall["total"];
  state.counters["fps_cpu"] = static_cast<double>(F) * iterations / t.cpu["total"];
  state.counters["predicted"] = static_cast<double>(predicted);
  state.counters["guises"] = static_cast<double>(guise_count);
  state.counters["points"] = cm.N();
  state.counters["vertices"] = cm.surface.num_vertices();
  state.counters["peak_rss_MB"] = rss;
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  state.counters["ru_maxrss_MB"] = static_cast<double>(u.ru_maxrss) / 1024.0;
}

int64_t session_frames() {
  const char* env = std::getenv("RATBODY_BENCH_PREDICT_FRAMES");
  return env ? std::atoll(env) : 1024;
}

// Rows: backend, meshes or not, chunk size, the initial guess's solver. The CLI's chunk is 256 and its solver
// batched; chunks of 1 and 64 and CHOLMOD are the baselines bench/RESULTS.md divides by.
#define PREDICT_ROW(NAME, BACKEND, MESHES, CHUNK, SOLVER)                                                     \
  void NAME(benchmark::State& s) { predict_session(s, BACKEND, MESHES, model::InitialGuessSolver::SOLVER); } \
  BENCHMARK(NAME)->Args({session_frames(), CHUNK})->Iterations(1)->UseManualTime()->Unit(benchmark::kSecond)

PREDICT_ROW(predict_session_points_ref, "ref", false, 256, batched);
PREDICT_ROW(predict_session_points_ref_cholmod, "ref", false, 256, cholmod);
PREDICT_ROW(predict_session_points_vk, "vk", false, 256, batched);
PREDICT_ROW(predict_session_points_vk_chunk64, "vk", false, 64, batched);
PREDICT_ROW(predict_session_points_vk_chunk1, "vk", false, 1, batched);
PREDICT_ROW(predict_session_points_vk_cholmod, "vk", false, 256, cholmod);
PREDICT_ROW(predict_session_meshes_ref, "ref", true, 256, batched);
PREDICT_ROW(predict_session_meshes_vk, "vk", true, 256, batched);

}  // namespace

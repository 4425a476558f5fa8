// Throughput of predict on a long session (issue 19, item 7): frames per second for surface points alone and with
// dense meshes, where the time goes, and the peak memory, on the ref and vk backends.
//   ratbody_bench --benchmark_filter=predict_session
//
// The session: the DANNCE fixture (../shared/fixtures/dannce/save_data_AVG.mat through assets/maps/dannce_mouse22.json)
// repeated to the benchmark's frame count and written once as an Anipose CSV (frames numbered 0, 1, ...), the format
// most labs bring; read back with io::read_keypoints as `ratbody predict --keypoints` reads it. A rat new to the model
// (as every lab's rat is): new-rat parameters from all its frames, each point in the guise of the met rat that carries
// its bead (the CLI's default). Then chunks of kChunk frames go through the library's steps as `ratbody predict` does
// them (src/cli/cmd_predict.cpp), each chunk's files written (surface CSV, HDF5, one point-cloud PLY per frame, with
// meshes one mesh PLY per frame) into a scratch folder and deleted again, so that 54,000 frames need no 15 GB of disk.
// Chunks bound the memory: the whole-session arrays of today's CLI (every frame's prepared inputs, points, meshes)
// are not built, so this is what a streaming predict can reach, not what `ratbody predict` does today.
//
// Counters (seconds over the whole session): read (the keypoint file, the frames, the new rat's size), guess (prepare:
// the ARAP initial guess of every frame), network (predict_world), guises (predict_in_guises: prepare and network
// again per guise), dense (dense_surfaces: ARAP of the whole surface onto the predictions), write (the files);
// each also as process CPU seconds (NAME_cpu_s; all threads); fps = frames / wall time, fps_cpu = frames / CPU
// time; peak_rss_MB = the process's peak resident memory during the run (VmHWM, reset before it through
// /proc/self/clear_refs; ru_maxrss_MB is getrusage's, over the process's life).
//
// The model: $RATBODY_BENCH_MODEL, or else one made once by the built tool beside this binary (../ratbody): the
// default network (64 wide, 4 heads, 2 + 2 layers) trained 1 epoch on split D2-a (two rats, so a new rat is
// predicted in two guises) of 120 simulated frames, cached in predict_model/ beside the binary. Its weights do not
// change the cost; its size (points, vertices, met rats) does.
//
// Frames: $RATBODY_BENCH_PREDICT_FRAMES (54000 is the 15-minute 60 Hz session), else 1024 (one chunk). The
// cost per chunk is the same from chunk to chunk, so a shorter run extrapolates linearly.
#include <benchmark/benchmark.h>
#include <sys/resource.h>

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
#include "ratbody/model/dense_surface.hpp"
#include "ratbody/model/new_rat.hpp"

using namespace ratbody;
namespace fs = std::filesystem;

namespace {

constexpr size_t kChunk = 1024;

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

std::vector<model::Frame> frames_of(const io::KeypointTrack& kp, size_t begin, size_t end, const std::string& rat) {
  std::vector<model::Frame> out;
  const int K = static_cast<int>(kp.num_keypoints());
  for (size_t f = begin; f < end; ++f) {
    model::Frame fr;
    fr.session = "predict", fr.individual = rat, fr.frame = kp.frames[f];
    fr.keypoints = Eigen::MatrixXd::Zero(K, 3);
    fr.observed.assign(K, false);
    for (int k = 0; k < K; ++k)
      if (kp.is_observed(f, k)) {
        fr.observed[k] = true;
        for (int c = 0; c < 3; ++c) fr.keypoints(k, c) = kp.point(f, k)[c];
      }
    out.push_back(std::move(fr));
  }
  return out;
}

void predict_session(benchmark::State& state, const char* backend, bool meshes) {
  const size_t F = static_cast<size_t>(state.range(0));
  const std::string input = session_file(F);
  auto be = bench::backend(backend);
  auto m = model::load_checkpoint(model_path(), *be);
  auto& cm = m->canonical();
  const std::vector<model::RatParams> met = cm.rats;
  const fs::path scratch = fs::temp_directory_path() / "ratbody_bench_predict_out";
  Stopwatch t;
  size_t predicted = 0, guise_count = 0;
  double rss = 0;
  for (auto _ : state) {
    cm.rats = met;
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
    cm.rats.push_back(cm.new_rat_params("rat", frames_of(kp, 0, kp.num_frames(), "rat"), met));
    const auto guises = model::new_rat_guises(cm, "rat", cm.rats.back().size, met);
    guise_count = guises.size();
    const int rat = cm.rat_index("rat");
    t.lap("read");
    for (size_t begin = 0, chunk = 0; begin < F; begin += kChunk, ++chunk) {
      const auto frames = frames_of(kp, begin, std::min(F, begin + kChunk), "rat");
      t.lap("read");
      const auto prepared = m->prepare(frames);
      t.lap("guess");
      auto points = m->predict_world(prepared);
      t.lap("network");
      model::predict_in_guises(*m, rat, guises, frames, prepared, points);
      t.lap("guises");
      std::vector<Eigen::MatrixXd> V;
      if (meshes) V = model::dense_surfaces(cm, prepared, points);
      t.lap("dense");

      io::SurfaceTrack s;
      s.point_names = cm.point_names;
      for (size_t k = 0; k < prepared.size(); ++k) {
        s.frames.push_back(prepared[k].frame);
        for (int j = 0; j < cm.N(); ++j)
          for (int c = 0; c < 3; ++c) s.xyz.push_back(static_cast<float>(points[k](j, c)));
      }
      const fs::path dir = scratch / std::to_string(chunk);
      fs::create_directories(dir);
      io::write_surface_csv((dir / "surface.csv").string(), s);
      io::write_surface_h5((dir / "surface.h5").string(), s);
      io::write_surface_ply_points((dir / "points").string(), "points", s);
      if (meshes) {
        io::SurfaceTrack ms;
        for (int v = 0; v < cm.surface.num_vertices(); ++v) ms.point_names.push_back("v" + std::to_string(v));
        std::vector<int> faces;
        for (int f = 0; f < cm.surface.num_faces(); ++f)
          for (int c = 0; c < 3; ++c) faces.push_back(cm.surface.F(f, c));
        ms.frames = s.frames;
        for (const auto& v : V)
          for (Eigen::Index i = 0; i < v.rows(); ++i)
            for (int c = 0; c < 3; ++c) ms.xyz.push_back(static_cast<float>(v(i, c)));
        io::write_surface_ply_meshes((dir / "meshes").string(), "mesh", ms, faces);
      }
      t.lap("write");
      predicted += prepared.size();
      fs::remove_all(dir);  // not timed: keeps the disk bounded
      t.restart();
    }
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    state.SetIterationTime(wall);
    t.wall["total"] += wall;
    t.cpu["total"] += bench::process_cpu_seconds() - cpu_start;
    rss = peak_rss_mb();
  }
  cm.rats = met;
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

#define PREDICT_ROW(NAME, BACKEND, MESHES)                                                                     \
  void NAME(benchmark::State& s) { predict_session(s, BACKEND, MESHES); }                                      \
  BENCHMARK(NAME)->Arg(session_frames())->Iterations(1)->UseManualTime()->Unit(benchmark::kSecond)

PREDICT_ROW(predict_session_points_ref, "ref", false);
PREDICT_ROW(predict_session_points_vk, "vk", false);
PREDICT_ROW(predict_session_meshes_ref, "ref", true);
PREDICT_ROW(predict_session_meshes_vk, "vk", true);

}  // namespace

// Keypoint readers: the real fixtures with the shipped maps (frame counts, values checked against the file
// read independently with libmatio / libhdf5), generated Anipose and DeepLabCut files, the ratbody dataset
// format, and for every reader truncated, garbled and metre-unit inputs giving a clear error before anything
// is written.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <matio.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <sstream>

#include "ratbody/error.hpp"
#include "ratbody/io/keypoints.hpp"
#include "ratbody/io/surface.hpp"
#include "ratbody/data/dataset.hpp"
#include "ratbody/atomic_file.hpp"
#include "support/files.hpp"

using namespace ratbody;
using namespace ratbody::io;
using ratbody::test::error_of;
using ratbody::test::temp_path;
using ratbody::test::write_text;
namespace fs = std::filesystem;

namespace {

const std::string kShared = RATBODY_SHARED_DIR;
const std::string kMaps = std::string(RATBODY_SOURCE_DIR) + "/assets/maps/";
const std::string kDannce = kShared + "/fixtures/dannce/save_data_AVG.mat";
const std::string kSleap = kShared + "/fixtures/sleap_anipose/mouse_points3d.h5";

size_t model_index(const std::string& name) {
  for (size_t k = 0; k < kModelKeypoints.size(); ++k)
    if (name == kModelKeypoints[k]) return k;
  ADD_FAILURE() << name;
  return 0;
}

// The file read independently: a MAT variable as doubles (column-major) and its dims.
std::vector<double> mat_variable(const std::string& path, const char* name, std::vector<size_t>* dims = nullptr) {
  mat_t* m = Mat_Open(path.c_str(), MAT_ACC_RDONLY);
  EXPECT_NE(m, nullptr);
  matvar_t* v = Mat_VarRead(m, name);
  EXPECT_NE(v, nullptr);
  size_t n = 1;
  if (dims) dims->clear();
  for (int i = 0; i < v->rank; ++i) {
    n *= v->dims[i];
    if (dims) dims->push_back(v->dims[i]);
  }
  EXPECT_EQ(v->class_type, MAT_C_DOUBLE);
  std::vector<double> out(static_cast<const double*>(v->data), static_cast<const double*>(v->data) + n);
  Mat_VarFree(v);
  Mat_Close(m);
  return out;
}

// Writes pred / p_max / sampleID as a MAT file of the given version (v5 or v7.3) with pred scaled.
void write_dannce(const std::string& path, mat_ft version, double scale, size_t frames = 0) {
  std::vector<size_t> d;
  std::vector<double> pred = mat_variable(kDannce, "pred", &d);
  std::vector<double> pmax = mat_variable(kDannce, "p_max");
  std::vector<double> ids = mat_variable(kDannce, "sampleID");
  size_t F = frames ? frames : d[0];
  const size_t K = d[2];
  std::vector<double> p2(F * 3 * K), m2(F * K), i2(ids.begin(), ids.begin() + F);
  for (size_t f = 0; f < F; ++f)
    for (size_t k = 0; k < K; ++k) {
      m2[f + F * k] = pmax[f + d[0] * k];
      for (size_t c = 0; c < 3; ++c) p2[f + F * (c + 3 * k)] = pred[f + d[0] * (c + 3 * k)] * scale;
    }
  fs::remove(path);
  mat_t* m = Mat_CreateVer(path.c_str(), nullptr, version);
  ASSERT_NE(m, nullptr);
  size_t dp[3] = {F, 3, K}, dm[2] = {F, K}, di[2] = {1, F};
  for (auto [name, rank, dims, data] : {std::tuple{"pred", 3, dp, p2.data()}, std::tuple{"p_max", 2, dm, m2.data()},
                                        std::tuple{"sampleID", 2, di, i2.data()}}) {
    matvar_t* v = Mat_VarCreate(name, MAT_C_DOUBLE, MAT_T_DOUBLE, rank, dims, data, 0);
    ASSERT_NE(v, nullptr);
    ASSERT_EQ(Mat_VarWrite(m, v, MAT_COMPRESSION_NONE), 0);
    Mat_VarFree(v);
  }
  Mat_Close(m);
}

std::vector<double> h5_tracks(const std::string& path, std::vector<hsize_t>* dims) {
  hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  hid_t d = H5Dopen2(f, "tracks", H5P_DEFAULT);
  hid_t s = H5Dget_space(d);
  dims->resize(4);
  H5Sget_simple_extent_dims(s, dims->data(), nullptr);
  std::vector<double> v((*dims)[0] * (*dims)[1] * (*dims)[2] * (*dims)[3]);
  H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
  H5Sclose(s);
  H5Dclose(d);
  H5Fclose(f);
  return v;
}

void write_tracks(const std::string& path, const std::vector<double>& v, std::vector<hsize_t> dims) {
  hid_t f = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  hid_t s = H5Screate_simple(4, dims.data(), nullptr);
  hid_t d = H5Dcreate2(f, "tracks", H5T_IEEE_F64LE, s, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
  H5Dclose(d);
  H5Sclose(s);
  H5Fclose(f);
}

std::string cut(const std::string& src, const std::string& name, double fraction) {
  const std::string bytes = test::read_file(src);
  return write_text(name, bytes.substr(0, static_cast<size_t>(bytes.size() * fraction)));
}

// The file with `n` bytes at `offset` replaced by a fixed pattern.
std::string garble(const std::string& src, const std::string& name, size_t offset, size_t n) {
  std::string bytes = test::read_file(src);
  for (size_t i = offset; i < offset + n && i < bytes.size(); ++i) bytes[i] = static_cast<char>(0xA5 ^ (i * 37));
  return write_text(name, bytes);
}

// What `ratbody predict` does first: read, then write. A bad input must leave no output behind.
std::string read_then_write(const std::string& path, KeypointFormat fmt, const std::optional<KeypointMap>& map,
                            const KeypointReadOptions& o = {}) {
  const std::string out = temp_path("never_written.csv");
  fs::remove(out);
  const std::string msg = error_of([&] {
    KeypointTrack t = read_keypoints(path, fmt, map, o);
    SurfaceTrack s{{"p"}, t.frames, std::vector<float>(t.frames.size() * 3, 0.f), {}};
    write_surface_csv(out, s);
  });
  EXPECT_FALSE(fs::exists(out)) << "output written despite: " << msg;
  EXPECT_FALSE(fs::exists(ratbody::temporary_path(out)));
  return msg;
}

// ---- generated Anipose / DLC inputs --------------------------------------------------------------------
const std::vector<std::string> kRatParts = {"snout",        "left_eye",      "right_eye",    "left_ear",
                                            "right_ear",    "left_forepaw",  "right_forepaw", "left_hindpaw",
                                            "right_hindpaw", "tailbase",     "spine_mid"};

// A plausible standing rat in mm (head forward along +x, paws on the floor z = 0..3), walking a little
// per frame; spine_mid is a part the model does not use.
float part_coord(size_t f, size_t k, int c) {
  static const float base[11][3] = {{100, 0, 40},  {85, 10, 50},   {85, -10, 50},  {70, 15, 55},
                                    {70, -15, 55}, {60, 20, 2},    {55, -20, 0},   {-30, 25, 1},
                                    {-35, -25, 3}, {-70, 0, 30},   {0, 0, 60}};
  const float walk[3] = {6.5f, 2.25f, 0.f};
  return base[k][c] + walk[c] * static_cast<float>(f) + 0.125f * static_cast<float>(c);
}

// Anipose triangulate output; (frame 1, left_eye) is NaN, (frame 2, right_ear) has score 0.1.
std::string anipose_csv(size_t frames, double scale = 1) {
  std::ostringstream os;
  for (const auto& bp : kRatParts) os << bp << "_x," << bp << "_y," << bp << "_z," << bp << "_error," << bp << "_ncams," << bp << "_score,";
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) os << "M_" << i << j << ",";
  os << "center_0,center_1,center_2,fnum\n";
  os.precision(9);
  for (size_t f = 0; f < frames; ++f) {
    for (size_t k = 0; k < kRatParts.size(); ++k) {
      if (f == 1 && k == 1) {
        os << ",,,,0,,";
        continue;
      }
      for (int c = 0; c < 3; ++c) os << part_coord(f, k, c) * scale << ",";
      os << "1.25,3," << ((f == 2 && k == 4) ? 0.1 : 0.9) << ",";
    }
    os << "1,0,0,0,1,0,0,0,1,0,0,0," << f + 10 << "\n";
  }
  return os.str();
}

// DeepLabCut 3D CSV (optionally multi-animal) with NaN at (frame 1, left_eye) as an empty field.
std::string dlc_csv(size_t frames, bool individuals = false, double scale = 1) {
  std::vector<std::string> who = individuals ? std::vector<std::string>{"rat1", "rat2"} : std::vector<std::string>{""};
  std::ostringstream s, i, b, c;
  s << "scorer";
  i << "individuals";
  b << "bodyparts";
  c << "coords";
  for (const auto& w : who)
    for (const auto& bp : kRatParts)
      for (const char* co : {"x", "y", "z"}) {
        s << ",DLC_3D";
        i << "," << w;
        b << "," << bp;
        c << "," << co;
      }
  std::ostringstream os;
  os << s.str() << "\n";
  if (individuals) os << i.str() << "\n";
  os << b.str() << "\n" << c.str() << "\n";
  os.precision(9);
  for (size_t f = 0; f < frames; ++f) {
    os << f;
    for (size_t w = 0; w < who.size(); ++w)
      for (size_t k = 0; k < kRatParts.size(); ++k)
        for (int a = 0; a < 3; ++a) {
          os << ",";
          if (!(f == 1 && k == 1)) os << (part_coord(f, k, a) + 1000.f * w) * scale;
        }
    os << "\n";
  }
  return os.str();
}

KeypointMap rat_map() { return read_keypoint_map(kMaps + "anipose_dlc_rat_example.json"); }

}  // namespace

// ---- maps ----------------------------------------------------------------------------------------------
TEST(IoKeypointMap, ShippedMapsParse) {
  for (const char* name : {"dannce_mouse22.json", "sleap_mouse34.json", "anipose_dlc_rat_example.json"}) {
    const KeypointMap m = read_keypoint_map(kMaps + name);
    EXPECT_FALSE(m.skeleton.empty()) << name;
  }
  const KeypointMap d = read_keypoint_map(kMaps + "dannce_mouse22.json");
  EXPECT_EQ(d.sources[model_index("eye_left")], "");
  EXPECT_EQ(d.sources[model_index("nose")], "Snout");
  EXPECT_EQ(d.source_keypoints.size(), 22u);
}

// The shipped maps list the skeletons' names in the files' order: DANNCE's from mouse22_skeleton.mat,
// SLEAP's from the KP_NAMES list of test_mouse.yaml.
TEST(IoKeypointMap, ShippedMapsMatchTheSkeletonFiles) {
  mat_t* m = Mat_Open((kShared + "/fixtures/dannce/mouse22_skeleton.mat").c_str(), MAT_ACC_RDONLY);
  ASSERT_NE(m, nullptr);
  matvar_t* names = Mat_VarRead(m, "joint_names");
  ASSERT_NE(names, nullptr);
  ASSERT_EQ(names->class_type, MAT_C_CELL);
  const size_t n = names->dims[0] * names->dims[1];
  std::vector<std::string> dannce;
  for (size_t i = 0; i < n; ++i) {
    matvar_t* c = Mat_VarGetCell(names, static_cast<int>(i));
    ASSERT_NE(c, nullptr);
    dannce.emplace_back(static_cast<const char*>(c->data), c->dims[0] * c->dims[1]);
  }
  Mat_VarFree(names);
  Mat_Close(m);
  EXPECT_EQ(read_keypoint_map(kMaps + "dannce_mouse22.json").source_keypoints, dannce);

  std::ifstream yaml(kShared + "/fixtures/sleap_anipose/test_mouse.yaml");
  std::vector<std::string> sleap;
  std::string line;
  bool in_list = false;
  while (std::getline(yaml, line)) {
    if (line.rfind("KP_NAMES:", 0) == 0) {
      in_list = true;
      continue;
    }
    if (in_list && line.rfind("  - ", 0) == 0) sleap.push_back(line.substr(4));
    else if (in_list) break;
  }
  EXPECT_EQ(sleap.size(), 34u);
  EXPECT_EQ(read_keypoint_map(kMaps + "sleap_mouse34.json").source_keypoints, sleap);
}

TEST(IoKeypointMap, BadMapsNameTheField) {
  const std::string ok = test::read_file(kMaps + "anipose_dlc_rat_example.json");
  EXPECT_NE(error_of([&] { parse_keypoint_map("{\"format\": ", "m.json"); }).find("m.json: not valid JSON"), std::string::npos);
  std::string no_tail = ok;
  no_tail.replace(no_tail.find("\"tail_base\": \"tailbase\""), 23, "\"tail\": \"tailbase\"");
  EXPECT_NE(error_of([&] { parse_keypoint_map(no_tail, "m.json"); }).find("field keypoints.tail: not a model keypoint"), std::string::npos);
  std::string dup = ok;
  dup.replace(dup.find("\"right_eye\""), 11, "\"left_eye\"");
  EXPECT_NE(error_of([&] { parse_keypoint_map(dup, "m.json"); }).find("field keypoints.eye_right: 'left_eye' is already used"), std::string::npos);
  const std::string missing = R"({"format": "ratbody-keypoint-map", "version": 1, "keypoints": {"nose": "a"}})";
  EXPECT_NE(error_of([&] { parse_keypoint_map(missing, "m.json"); }).find("field keypoints.eye_left: missing"), std::string::npos);
  EXPECT_NE(error_of([&] { parse_keypoint_map(R"({"format": "x", "version": 1})", "m.json"); }).find("field format"), std::string::npos);
}

// A map's surface landmarks: the user's points that mark places of the surface beyond the ten keypoints.
TEST(IoKeypointMap, SurfaceLandmarksReadAndSelectTheirPoints) {
  const KeypointMap map = read_keypoint_map(kMaps + "dannce_mouse22.json");
  ASSERT_EQ(map.landmarks.size(), 2u);
  EXPECT_EQ(map.landmarks[0], (std::pair<std::string, std::string>{"tail:0.3", "Tail(mid)"}));
  EXPECT_EQ(map.landmarks[1], (std::pair<std::string, std::string>{"tail:0.6", "Tail(end)"}));
  const KeypointTrack src = read_source_points(kDannce, KeypointFormat::dannce, &map);
  const KeypointTrack lm = landmark_track(src, map);
  ASSERT_EQ(lm.keypoint_names, (std::vector<std::string>{"tail:0.3", "tail:0.6"}));
  ASSERT_EQ(lm.num_frames(), 1000u);
  std::vector<size_t> d;
  const std::vector<double> pred = mat_variable(kDannce, "pred", &d);
  for (size_t f : {size_t{0}, size_t{500}})
    for (auto [l, joint] : {std::pair{size_t{0}, 6}, std::pair{size_t{1}, 7}}) {  // Tail(mid), Tail(end): joints 7, 8
      ASSERT_TRUE(lm.is_observed(f, l));
      for (size_t c = 0; c < 3; ++c) EXPECT_EQ(lm.point(f, l)[c], static_cast<float>(pred[f + 1000 * (c + 3 * joint)]));
    }
  // No landmarks: an empty track.
  EXPECT_TRUE(landmark_track(src, read_keypoint_map(kMaps + "sleap_mouse34.json")).keypoint_names.empty());

  const std::string ok = test::read_file(kMaps + "anipose_dlc_rat_example.json");
  auto with = [&](const std::string& landmarks) {
    std::string m = ok;
    m.insert(m.rfind('}'), ", \"surface_landmarks\": " + landmarks);
    return m;
  };
  EXPECT_NE(error_of([&] { parse_keypoint_map(with("[\"tail\"]"), "m.json"); }).find("field surface_landmarks: expected an object"),
            std::string::npos);
  EXPECT_NE(error_of([&] { parse_keypoint_map(with("{\"tail_end\": 3}"), "m.json"); }).find("field surface_landmarks.tail_end"),
            std::string::npos);
  EXPECT_NE(error_of([&] { parse_keypoint_map(with("{\"tail_end\": \"tailbase\"}"), "m.json"); }).find("already used"),
            std::string::npos);
  KeypointMap other = map;
  other.landmarks = {{"tail_end", "TailTip"}};
  EXPECT_NE(error_of([&] { landmark_track(src, other); }).find("the map names 'TailTip' for the surface landmark tail_end"),
            std::string::npos);
}

// ---- DANNCE --------------------------------------------------------------------------------------------
TEST(IoKeypoints, DannceFixtureReadsWithItsMap) {
  const KeypointMap map = read_keypoint_map(kMaps + "dannce_mouse22.json");
  EXPECT_EQ(detect_keypoint_format(kDannce), KeypointFormat::dannce);
  const KeypointTrack t = read_keypoints(kDannce, KeypointFormat::automatic, map);
  std::vector<size_t> d;
  const std::vector<double> pred = mat_variable(kDannce, "pred", &d);
  const std::vector<double> ids = mat_variable(kDannce, "sampleID");
  ASSERT_EQ(d, (std::vector<size_t>{1000, 3, 22}));
  ASSERT_EQ(t.num_frames(), 1000u);
  ASSERT_EQ(t.num_keypoints(), 10u);
  EXPECT_EQ(t.source_format, "dannce");
  EXPECT_EQ(t.source_units, "mm");
  EXPECT_EQ(t.frames[0], 1);
  EXPECT_EQ(t.frames[1], 11);
  EXPECT_EQ(t.frames[999], static_cast<int>(ids[999]));
  // Eyes are never invented.
  for (size_t f = 0; f < t.num_frames(); ++f) {
    EXPECT_FALSE(t.is_observed(f, model_index("eye_left")));
    EXPECT_FALSE(t.is_observed(f, model_index("eye_right")));
    EXPECT_TRUE(std::isnan(t.point(f, model_index("eye_left"))[0]));
  }
  // Values against the file: Snout is joint 3 (index 2), HindpawR index 19, Tail(base) index 5.
  for (size_t f : {size_t{0}, size_t{417}, size_t{999}})
    for (auto [model, joint] : {std::pair{"nose", 2}, std::pair{"paw_back_right", 19}, std::pair{"tail_base", 5}}) {
      ASSERT_TRUE(t.is_observed(f, model_index(model)));
      for (size_t c = 0; c < 3; ++c)
        EXPECT_EQ(t.point(f, model_index(model))[c], static_cast<float>(pred[f + 1000 * (c + 3 * joint)]))
            << model << " frame " << f;
    }
  const double extent = median_body_extent(read_source_points(kDannce, KeypointFormat::dannce, &map));
  EXPECT_GT(extent, 50);
  EXPECT_LT(extent, 300);
}

TEST(IoKeypoints, DannceLowScoreIsMissing) {
  const KeypointMap map = read_keypoint_map(kMaps + "dannce_mouse22.json");
  const std::vector<double> pmax = mat_variable(kDannce, "p_max");
  KeypointReadOptions o;
  o.min_score = 0.1;  // DANNCE's p_max is the peak of a 3D softmax: median 0.18 for Snout in the fixture
  const KeypointTrack t = read_keypoints(kDannce, KeypointFormat::dannce, map, o);
  size_t low = 0;
  for (size_t f = 0; f < 1000; ++f) {
    const bool expect = pmax[f + 1000 * 2] >= 0.1;  // Snout
    low += !expect;
    EXPECT_EQ(t.is_observed(f, model_index("nose")), expect) << f;
  }
  EXPECT_GT(low, 0u) << "the threshold should drop some frames of the fixture";
}

TEST(IoKeypoints, DannceV73MatchesV5) {
  const KeypointMap map = read_keypoint_map(kMaps + "dannce_mouse22.json");
  const std::string v73 = temp_path("dannce_v73.mat");
  write_dannce(v73, MAT_FT_MAT73, 1.0);
  const KeypointTrack a = read_keypoints(kDannce, KeypointFormat::dannce, map);
  const KeypointTrack b = read_keypoints(v73, KeypointFormat::automatic, map);
  EXPECT_EQ(a.frames, b.frames);
  EXPECT_EQ(a.observed, b.observed);
  ASSERT_EQ(a.xyz.size(), b.xyz.size());
  for (size_t i = 0; i < a.xyz.size(); ++i)
    if (!std::isnan(a.xyz[i])) EXPECT_EQ(a.xyz[i], b.xyz[i]);
}

// A v7.3 file written without MATLAB's attributes (as h5py writes it: row-major [frames, 3, K]) behind the
// 512-byte MAT header reads the same too; a cut v7.3 file is an error.
TEST(IoKeypoints, DannceV73FromPython) {
  const KeypointMap map = read_keypoint_map(kMaps + "dannce_mouse22.json");
  std::vector<size_t> d;
  const std::vector<double> pred = mat_variable(kDannce, "pred", &d);
  const size_t F = d[0], K = d[2];
  std::vector<double> rowmajor(F * 3 * K);
  for (size_t f = 0; f < F; ++f)
    for (size_t c = 0; c < 3; ++c)
      for (size_t k = 0; k < K; ++k) rowmajor[(f * 3 + c) * K + k] = pred[f + F * (c + 3 * k)];
  const std::string p = temp_path("dannce_py73.mat");
  {
    hid_t fcpl = H5Pcreate(H5P_FILE_CREATE);
    H5Pset_userblock(fcpl, 512);
    hid_t f = H5Fcreate(p.c_str(), H5F_ACC_TRUNC, fcpl, H5P_DEFAULT);
    hsize_t dims[3] = {F, 3, K};
    hid_t s = H5Screate_simple(3, dims, nullptr);
    hid_t ds = H5Dcreate2(f, "pred", H5T_IEEE_F64LE, s, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    H5Dwrite(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, rowmajor.data());
    H5Dclose(ds);
    H5Sclose(s);
    H5Fclose(f);
    H5Pclose(fcpl);
    std::string bytes = test::read_file(p);
    std::string header = "MATLAB 7.3 MAT-file, written by a test";
    header.resize(128, ' ');
    header[124] = 0x00;
    header[125] = 0x02;
    header[126] = 'I';
    header[127] = 'M';
    bytes.replace(0, 128, header);
    write_text("dannce_py73.mat", bytes);
  }
  const KeypointTrack a = read_keypoints(kDannce, KeypointFormat::dannce, map);
  const KeypointTrack b = read_keypoints(p, KeypointFormat::dannce, map);
  EXPECT_EQ(b.frames.front(), 0);  // no sampleID: frames count from 0
  ASSERT_EQ(a.xyz.size(), b.xyz.size());
  for (size_t i = 0; i < a.xyz.size(); ++i)
    if (!std::isnan(a.xyz[i])) EXPECT_EQ(a.xyz[i], b.xyz[i]);
  const std::string v73 = temp_path("dannce_v73_full.mat");
  write_dannce(v73, MAT_FT_MAT73, 1.0);
  const std::string msg = read_then_write(cut(v73, "dannce_v73_cut.mat", 0.5), KeypointFormat::dannce, map);
  EXPECT_NE(msg.find("dannce_v73_cut.mat: cannot open as HDF5 (truncated or damaged file)"), std::string::npos) << msg;
}

TEST(IoKeypoints, DannceBadFilesAreClearErrors) {
  const KeypointMap map = read_keypoint_map(kMaps + "dannce_mouse22.json");
  std::string msg = read_then_write(cut(kDannce, "dannce_cut.mat", 0.5), KeypointFormat::dannce, map);
  EXPECT_NE(msg.find("dannce_cut.mat:byte "), std::string::npos) << msg;
  EXPECT_NE(msg.find("truncated"), std::string::npos) << msg;
  msg = read_then_write(cut(kDannce, "dannce_header.mat", 0.00005), KeypointFormat::dannce, map);
  EXPECT_NE(msg.find("not a MATLAB .mat file"), std::string::npos) << msg;
  msg = read_then_write(garble(kDannce, "dannce_garbled.mat", 0, 64), KeypointFormat::dannce, map);
  EXPECT_NE(msg.find("dannce_garbled.mat: not a MATLAB .mat file"), std::string::npos) << msg;
  msg = read_then_write(garble(kDannce, "dannce_garbled_tag.mat", 128, 16), KeypointFormat::dannce, map);
  EXPECT_NE(msg.find("dannce_garbled_tag.mat:byte 128: data element of type"), std::string::npos) << msg;
  // Metres: caught, then accepted when stated.
  const std::string metres = temp_path("dannce_metres.mat");
  write_dannce(metres, MAT_FT_MAT5, 0.001);
  msg = read_then_write(metres, KeypointFormat::dannce, map);
  EXPECT_NE(msg.find("dannce_metres.mat: looks like metres"), std::string::npos) << msg;
  EXPECT_NE(msg.find("--units m"), std::string::npos) << msg;
  KeypointReadOptions o;
  o.units = Units::m;
  const KeypointTrack t = read_keypoints(metres, KeypointFormat::dannce, map, o);
  const KeypointTrack ref = read_keypoints(kDannce, KeypointFormat::dannce, map);
  EXPECT_EQ(t.source_units, "m");
  EXPECT_NEAR(t.point(3, 0)[0], ref.point(3, 0)[0], 1e-3);
  // No map: the file has no names.
  msg = error_of([&] { read_keypoints(kDannce, KeypointFormat::dannce); });
  EXPECT_NE(msg.find("source_keypoints"), std::string::npos) << msg;
  // A map for another skeleton.
  const KeypointMap sleap = read_keypoint_map(kMaps + "sleap_mouse34.json");
  msg = error_of([&] { read_keypoints(kDannce, KeypointFormat::dannce, sleap); });
  EXPECT_NE(msg.find("holds 22 points per frame but the map's source_keypoints lists 34"), std::string::npos) << msg;
}

// ---- sleap-anipose -------------------------------------------------------------------------------------
// The fixture's up axis is -y (its floor normal is +y to 0.99 and the trunk lies on the -y side of the
// feet), so read as it is it fails the up check, naming -y; with --up -y it reads, rotated by -90° about x.
TEST(IoKeypoints, SleapFixtureReadsWithItsMap) {
  const KeypointMap map = read_keypoint_map(kMaps + "sleap_mouse34.json");
  EXPECT_EQ(detect_keypoint_format(kSleap), KeypointFormat::sleap);
  const std::string msg = read_then_write(kSleap, KeypointFormat::automatic, map);
  EXPECT_NE(msg.find("mouse_points3d.h5: +z is not up: the paws' floor normal"), std::string::npos) << msg;
  EXPECT_NE(msg.find("--up -y"), std::string::npos) << msg;
  KeypointReadOptions o;
  o.up = UpAxis::neg_y;
  const KeypointTrack t = read_keypoints(kSleap, KeypointFormat::automatic, map, o);
  EXPECT_EQ(t.source_up, "-y");
  std::vector<hsize_t> d;
  const std::vector<double> v = h5_tracks(kSleap, &d);
  ASSERT_EQ(d, (std::vector<hsize_t>{3600, 1, 34, 3}));
  ASSERT_EQ(t.num_frames(), 3600u);
  EXPECT_EQ(t.frames.front(), 0);
  EXPECT_EQ(t.frames.back(), 3599);
  EXPECT_EQ(t.source_format, "sleap");
  // Nose is node 0, Eye_L 24, MTP_R 33, TTI 3; the file's (x, y, z) is (x, z, -y) here.
  for (size_t f : {size_t{0}, size_t{1234}, size_t{3599}})
    for (auto [model, node] : {std::pair{"nose", 0}, std::pair{"eye_left", 24}, std::pair{"paw_back_right", 33},
                               std::pair{"tail_base", 3}}) {
      const double* p = &v[(f * 34 + node) * 3];
      EXPECT_EQ(t.point(f, model_index(model))[0], static_cast<float>(p[0])) << model;
      EXPECT_EQ(t.point(f, model_index(model))[1], static_cast<float>(p[2])) << model;
      EXPECT_EQ(t.point(f, model_index(model))[2], -static_cast<float>(p[1])) << model;
    }
  EXPECT_NEAR(t.point(0, 0)[0], 78.2622, 1e-4);  // as h5 tools print it
}

TEST(IoKeypoints, SleapTracksAndBadFiles) {
  const KeypointMap map = read_keypoint_map(kMaps + "sleap_mouse34.json");
  std::vector<hsize_t> d;
  std::vector<double> v = h5_tracks(kSleap, &d);
  // Two tracks: the second is the first moved by 500 mm, with node 0 NaN in frame 5.
  const size_t F = 50;
  std::vector<double> two(F * 2 * 34 * 3);
  for (size_t f = 0; f < F; ++f)
    for (size_t t = 0; t < 2; ++t)
      for (size_t k = 0; k < 34; ++k)
        for (size_t c = 0; c < 3; ++c)
          two[((f * 2 + t) * 34 + k) * 3 + c] = v[(f * 34 + k) * 3 + c] + 500.0 * t;
  two[((5 * 2 + 1) * 34 + 0) * 3 + 1] = std::nan("");
  const std::string p2 = temp_path("sleap_two.h5");
  write_tracks(p2, two, {F, 2, 34, 3});
  KeypointReadOptions o;
  o.up = UpAxis::neg_y;
  o.track = 1;
  const KeypointTrack t1 = read_keypoints(p2, KeypointFormat::sleap, map, o);
  EXPECT_EQ(t1.point(0, 0)[0], static_cast<float>(v[0] + 500.0));
  EXPECT_FALSE(t1.is_observed(5, 0));
  EXPECT_TRUE(t1.is_observed(6, 0));
  o.track = 2;
  EXPECT_NE(error_of([&] { read_keypoints(p2, KeypointFormat::sleap, map, o); }).find("has 2 track(s); track 2 does not exist"),
            std::string::npos);

  std::string msg = read_then_write(cut(kSleap, "sleap_cut.h5", 0.5), KeypointFormat::sleap, map);
  EXPECT_NE(msg.find("sleap_cut.h5"), std::string::npos) << msg;
  EXPECT_NE(msg.find("truncated"), std::string::npos) << msg;
  msg = read_then_write(garble(kSleap, "sleap_garbled.h5", 0, 8), KeypointFormat::sleap, map);
  EXPECT_NE(msg.find("sleap_garbled.h5: not an HDF5 file"), std::string::npos) << msg;
  msg = read_then_write(write_text("sleap_text.h5", "tracks,1,2,3\n"), KeypointFormat::automatic, map);
  EXPECT_NE(msg.find("not an HDF5 file"), std::string::npos) << msg;
  for (double& x : v) x *= 0.001;
  const std::string metres = temp_path("sleap_metres.h5");
  write_tracks(metres, v, d);
  msg = read_then_write(metres, KeypointFormat::sleap, map);
  EXPECT_NE(msg.find("sleap_metres.h5: looks like metres"), std::string::npos) << msg;
  // Wrong shape.
  const std::string flat = temp_path("sleap_flat.h5");
  write_tracks(flat, std::vector<double>(34 * 3 * 4), {4, 1, 34, 3});
  {
    hid_t f = H5Fcreate(flat.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    hsize_t dims[2] = {10, 3};
    hid_t s = H5Screate_simple(2, dims, nullptr);
    hid_t ds = H5Dcreate2(f, "tracks", H5T_IEEE_F64LE, s, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    H5Dclose(ds);
    H5Sclose(s);
    H5Fclose(f);
  }
  msg = read_then_write(flat, KeypointFormat::sleap, map);
  EXPECT_NE(msg.find("dataset tracks: is [10, 3], expected [frames, tracks, nodes, 3]"), std::string::npos) << msg;
}

// ---- Anipose -------------------------------------------------------------------------------------------
TEST(IoKeypoints, AniposeCsv) {
  const std::string p = write_text("pose3d.csv", anipose_csv(6));
  EXPECT_EQ(detect_keypoint_format(p), KeypointFormat::anipose);
  const KeypointTrack t = read_keypoints(p, KeypointFormat::automatic, rat_map());
  ASSERT_EQ(t.num_frames(), 6u);
  EXPECT_EQ(t.frames, (std::vector<int>{10, 11, 12, 13, 14, 15}));
  EXPECT_EQ(t.source_format, "anipose");
  for (size_t f = 0; f < 6; ++f)
    for (size_t k = 0; k < 10; ++k) {  // model keypoint k is rat part k
      const bool nan_point = f == 1 && k == 1;
      EXPECT_EQ(t.is_observed(f, k), !nan_point);
      if (!nan_point)
        for (int c = 0; c < 3; ++c) EXPECT_EQ(t.point(f, k)[c], part_coord(f, k, c));
    }
  KeypointReadOptions o;
  o.min_score = 0.5;
  const KeypointTrack s = read_keypoints(p, KeypointFormat::anipose, rat_map(), o);
  EXPECT_FALSE(s.is_observed(2, 4));
  EXPECT_TRUE(s.is_observed(3, 4));
  // The source track keeps the extra part.
  const KeypointTrack src = read_source_points(p, KeypointFormat::anipose, nullptr);
  EXPECT_EQ(src.keypoint_names, kRatParts);
  // Without a map the names must be the model's.
  const std::string msg = error_of([&] { read_keypoints(p, KeypointFormat::anipose); });
  EXPECT_NE(msg.find("has no point named 'nose' and no map was given"), std::string::npos) << msg;
}

TEST(IoKeypoints, AniposeBadFilesAreClearErrors) {
  const std::string good = anipose_csv(6);
  std::string msg = read_then_write(write_text("pose3d_cut.csv", good.substr(0, good.size() - 40)), KeypointFormat::anipose, rat_map());
  EXPECT_NE(msg.find("pose3d_cut.csv:line 7: the file ends inside this line"), std::string::npos) << msg;
  EXPECT_NE(msg.find("truncated"), std::string::npos) << msg;
  std::string bad = good;
  const size_t line3 = bad.find('\n', bad.find('\n', bad.find('\n') + 1) + 1) + 1;  // start of line 4
  bad.replace(line3, 3, "1x3");
  msg = read_then_write(write_text("pose3d_garbled.csv", bad), KeypointFormat::anipose, rat_map());
  EXPECT_NE(msg.find("pose3d_garbled.csv:line 4, column 1 (snout_x): expected a number"), std::string::npos) << msg;
  msg = read_then_write(write_text("pose3d_metres.csv", anipose_csv(6, 0.001)), KeypointFormat::anipose, rat_map());
  EXPECT_NE(msg.find("pose3d_metres.csv: looks like metres"), std::string::npos) << msg;
  std::string header = good;
  header.replace(0, 7, "snout_q");
  msg = read_then_write(write_text("pose3d_header.csv", header), KeypointFormat::anipose, rat_map());
  EXPECT_NE(msg.find("line 1, column 1 (snout_q): unexpected column"), std::string::npos) << msg;
  msg = read_then_write(write_text("pose3d_binary.csv", std::string("a_x,fnum\n\0\0\x01", 12)), KeypointFormat::anipose, rat_map());
  EXPECT_NE(msg.find("NUL bytes"), std::string::npos) << msg;
  const std::string short_row = good.substr(0, good.rfind(',', good.size() - 1)) + "\n";
  msg = read_then_write(write_text("pose3d_short.csv", short_row), KeypointFormat::anipose, rat_map());
  EXPECT_NE(msg.find("pose3d_short.csv:line 7: has"), std::string::npos) << msg;
}

// ---- DeepLabCut ----------------------------------------------------------------------------------------
TEST(IoKeypoints, DlcCsv) {
  const std::string p = write_text("dlc3d.csv", dlc_csv(5));
  EXPECT_EQ(detect_keypoint_format(p), KeypointFormat::dlc);
  const KeypointTrack t = read_keypoints(p, KeypointFormat::automatic, rat_map());
  ASSERT_EQ(t.num_frames(), 5u);
  EXPECT_EQ(t.frames, (std::vector<int>{0, 1, 2, 3, 4}));
  EXPECT_FALSE(t.is_observed(1, 1));
  EXPECT_EQ(t.point(3, 9)[2], part_coord(3, 9, 2));
  // Multi-animal: choose the individual.
  const std::string ma = write_text("dlc3d_ma.csv", dlc_csv(5, true));
  EXPECT_NE(error_of([&] { read_keypoints(ma, KeypointFormat::dlc, rat_map()); }).find("individuals rat1, rat2: choose one"),
            std::string::npos);
  KeypointReadOptions o;
  o.individual = "rat2";
  const KeypointTrack t2 = read_keypoints(ma, KeypointFormat::dlc, rat_map(), o);
  EXPECT_EQ(t2.point(3, 9)[0], part_coord(3, 9, 0) + 1000.f);
}

TEST(IoKeypoints, DlcCsvBadFilesAreClearErrors) {
  const std::string good = dlc_csv(5);
  std::string msg = read_then_write(write_text("dlc_cut.csv", good.substr(0, good.size() - 30)), KeypointFormat::dlc, rat_map());
  EXPECT_NE(msg.find("dlc_cut.csv:line 8: the file ends inside this line"), std::string::npos) << msg;
  const std::string short_row = good.substr(0, good.rfind(',', good.size() - 1)) + "\n";
  msg = read_then_write(write_text("dlc_short.csv", short_row), KeypointFormat::dlc, rat_map());
  EXPECT_NE(msg.find("dlc_short.csv:line 8: has 33 fields, expected 34"), std::string::npos) << msg;
  std::string bad = good;
  bad.replace(bad.find("\n3,") + 3, 2, "zz");
  msg = read_then_write(write_text("dlc_garbled.csv", bad), KeypointFormat::dlc, rat_map());
  EXPECT_NE(msg.find("dlc_garbled.csv:line 7, column 2 (snout x): expected a number"), std::string::npos) << msg;
  msg = read_then_write(write_text("dlc_metres.csv", dlc_csv(5, false, 0.001)), KeypointFormat::dlc, rat_map());
  EXPECT_NE(msg.find("dlc_metres.csv: looks like metres"), std::string::npos) << msg;
  std::string twod = good;
  for (size_t at = twod.find(",z"); at != std::string::npos; at = twod.find(",z", at)) twod.replace(at, 2, ",likelihood");
  msg = read_then_write(write_text("dlc_2d.csv", twod), KeypointFormat::dlc, rat_map());
  EXPECT_NE(msg.find("has no z column: a 2D DeepLabCut file?"), std::string::npos) << msg;
  msg = read_then_write(write_text("dlc_header.csv", "scorer,a,b\nbodyparts,x\ncoords,x,y\n"), KeypointFormat::dlc, rat_map());
  EXPECT_NE(msg.find("dlc_header.csv:line 2: header row has 2 fields"), std::string::npos) << msg;
}

// DeepLabCut's HDF5 is a pandas "table": /df_with_missing/table with rows {index, values_block_0[3K]}.
// Written here the way PyTables lays it out (no DLC .h5 fixture exists in ../shared).
TEST(IoKeypoints, DlcH5Table) {
  const size_t F = 4, K = kRatParts.size();
  struct Row {
    int64_t index;
    double values[33];
  };
  ASSERT_EQ(K * 3, 33u);
  std::vector<Row> rows(F);
  for (size_t f = 0; f < F; ++f) {
    rows[f].index = static_cast<int64_t>(f + 100);
    for (size_t k = 0; k < K; ++k)
      for (int c = 0; c < 3; ++c) rows[f].values[3 * k + c] = (f == 2 && k == 0) ? std::nan("") : part_coord(f, k, c);
  }
  auto write = [&](const std::string& path, double scale) {
    std::vector<Row> r = rows;
    for (auto& row : r)
      for (double& v : row.values) v *= scale;
    hid_t file = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    hid_t g = H5Gcreate2(file, "df_with_missing", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    const hsize_t n = 33;
    hid_t arr = H5Tarray_create2(H5T_IEEE_F64LE, 1, &n);
    hid_t t = H5Tcreate(H5T_COMPOUND, sizeof(Row));
    H5Tinsert(t, "index", HOFFSET(Row, index), H5T_STD_I64LE);
    H5Tinsert(t, "values_block_0", HOFFSET(Row, values), arr);
    const hsize_t dims = F;
    hid_t s = H5Screate_simple(1, &dims, nullptr);
    hid_t d = H5Dcreate2(g, "table", t, s, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    H5Dwrite(d, t, H5S_ALL, H5S_ALL, H5P_DEFAULT, r.data());
    H5Dclose(d);
    H5Sclose(s);
    H5Tclose(t);
    H5Tclose(arr);
    H5Gclose(g);
    H5Fclose(file);
  };
  const std::string p = temp_path("dlc3d.h5");
  write(p, 1.0);
  KeypointMap map = rat_map();
  map.source_keypoints = kRatParts;
  EXPECT_EQ(detect_keypoint_format(p), KeypointFormat::dlc);
  const KeypointTrack t = read_keypoints(p, KeypointFormat::automatic, map);
  EXPECT_EQ(t.frames, (std::vector<int>{100, 101, 102, 103}));
  EXPECT_FALSE(t.is_observed(2, 0));
  EXPECT_EQ(t.point(3, 5)[1], part_coord(3, 5, 1));
  EXPECT_NE(error_of([&] { read_keypoints(p, KeypointFormat::dlc, rat_map()); }).find("source_keypoints"), std::string::npos);
  std::string msg = read_then_write(cut(p, "dlc_cut.h5", 0.6), KeypointFormat::dlc, map);
  EXPECT_NE(msg.find("dlc_cut.h5"), std::string::npos) << msg;
  msg = read_then_write(garble(p, "dlc_garbled.h5", 0, 8), KeypointFormat::dlc, map);
  EXPECT_NE(msg.find("dlc_garbled.h5: not an HDF5 file"), std::string::npos) << msg;
  const std::string metres = temp_path("dlc_metres.h5");
  write(metres, 0.001);
  msg = read_then_write(metres, KeypointFormat::dlc, map);
  EXPECT_NE(msg.find("dlc_metres.h5: looks like metres"), std::string::npos) << msg;
}

// ---- the ratbody dataset format ------------------------------------------------------------------------
namespace {

std::string write_small_dataset(const std::string& name, double scale) {
  data::Dataset d;
  d.keypoint_names = model_keypoint_names();
  d.individuals = {{"rat_a", 7, "s1", 0}, {"rat_b", 11, "s2", 0}};
  for (int f = 0; f < 4; ++f)
    for (size_t k = 0; k < 10; ++k) {
      if (f == 2 && k == 3) continue;  // not observed
      for (const char* who : {"rat_a", "rat_b"})
        d.keypoints.push_back({who[4] == 'a' ? "s1" : "s2", f, who, d.keypoint_names[k],
                               (k * 20.0 - 90 + f) * scale, (k % 3 * 10.0) * scale, (40.0 + (who[4] == 'b') * 7) * scale});
    }
  const std::string dir = temp_path(name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  data::write_dataset(dir, d);
  return dir;
}

}  // namespace

TEST(IoKeypoints, RatbodyDataset) {
  const std::string dir = write_small_dataset("ds_mm", 1.0);
  EXPECT_EQ(detect_keypoint_format(dir), KeypointFormat::ratbody);
  EXPECT_EQ(detect_keypoint_format(dir + "/keypoints.csv"), KeypointFormat::ratbody);
  EXPECT_NE(error_of([&] { read_keypoints(dir); }).find("several sessions (s1, s2): choose one"), std::string::npos);
  KeypointReadOptions o;
  o.session = "s2";
  const KeypointTrack t = read_keypoints(dir + "/keypoints.csv", KeypointFormat::automatic, std::nullopt, o);
  EXPECT_EQ(t.frames, (std::vector<int>{0, 1, 2, 3}));
  EXPECT_FALSE(t.is_observed(2, 3));
  EXPECT_TRUE(t.is_observed(2, 4));
  EXPECT_EQ(t.point(1, 9)[0], static_cast<float>(9 * 20.0 - 90 + 1));
  EXPECT_EQ(t.point(1, 9)[2], 47.0f);
  o.session = "s9";
  EXPECT_NE(error_of([&] { read_keypoints(dir, KeypointFormat::ratbody, std::nullopt, o); }).find("no session 's9'"),
            std::string::npos);
}

TEST(IoKeypoints, RatbodyDatasetBadFilesAreClearErrors) {
  KeypointReadOptions o;
  o.session = "s1";
  const std::string metres = write_small_dataset("ds_m", 0.001);
  std::string msg = read_then_write(metres, KeypointFormat::ratbody, std::nullopt, o);
  EXPECT_NE(msg.find("looks like metres"), std::string::npos) << msg;
  const std::string dir = write_small_dataset("ds_cut", 1.0);
  const std::string kp = dir + "/keypoints.csv";
  const std::string text = test::read_file(kp);
  write_text("ds_cut/keypoints.csv", text.substr(0, text.size() - 9));
  msg = read_then_write(dir, KeypointFormat::ratbody, std::nullopt, o);
  EXPECT_NE(msg.find("keypoints.csv:"), std::string::npos) << msg;  // data::read_dataset's message: file:line
  EXPECT_NE(msg.find("fields, expected 7"), std::string::npos) << msg;
  std::string g = text;
  g.replace(g.find("\ns1,1,") + 1, 4, "s1,x");
  write_text("ds_cut/keypoints.csv", g);
  msg = read_then_write(dir, KeypointFormat::ratbody, std::nullopt, o);
  EXPECT_NE(msg.find("keypoints.csv"), std::string::npos) << msg;
}

// Each stated up axis becomes +z by a proper rotation: lengths and the handedness (the sign of a triple
// product) are kept, and the new z is the named axis.
TEST(IoKeypoints, UpAxisRotations) {
  const std::string p = write_text("pose3d_up.csv", anipose_csv(3));
  const KeypointTrack ref = read_source_points(p, KeypointFormat::anipose, nullptr);
  auto vec = [](const KeypointTrack& t, size_t a, size_t b) {
    std::array<double, 3> v;
    for (int c = 0; c < 3; ++c) v[c] = t.point(0, b)[c] - t.point(0, a)[c];
    return v;
  };
  auto triple = [&](const KeypointTrack& t) {
    const auto a = vec(t, 0, 2), b = vec(t, 0, 4), c = vec(t, 0, 9);
    return a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) + a[2] * (b[0] * c[1] - b[1] * c[0]);
  };
  for (auto [name, axis, sign] : {std::tuple{"+z", 2, 1}, std::tuple{"-z", 2, -1}, std::tuple{"+y", 1, 1},
                                  std::tuple{"-y", 1, -1}, std::tuple{"+x", 0, 1}, std::tuple{"-x", 0, -1}}) {
    KeypointReadOptions o;
    o.up = parse_up_axis(name);
    const KeypointTrack t = read_source_points(p, KeypointFormat::anipose, nullptr, o);
    EXPECT_EQ(t.source_up, name);
    for (size_t k = 0; k < ref.num_keypoints(); ++k) {
      if (!ref.is_observed(0, k)) continue;
      EXPECT_EQ(t.point(0, k)[2], sign * ref.point(0, k)[axis]) << name;
    }
    EXPECT_NEAR(triple(t), triple(ref), 1e-6 * std::fabs(triple(ref))) << name;
    EXPECT_NE(triple(ref), 0.0);
  }
  // Upside down: the automatic check names the axis.
  KeypointReadOptions o;
  o.up = UpAxis::neg_z;  // rotating a +z-up file by 180° puts the head below the paws
  const std::string flipped = temp_path("pose3d_flipped.csv");
  {
    const KeypointTrack t = read_source_points(p, KeypointFormat::anipose, nullptr, o);
    std::string text = anipose_csv(0);
    std::ostringstream os;
    os.precision(9);
    for (size_t f = 0; f < t.num_frames(); ++f) {
      for (size_t k = 0; k < t.num_keypoints(); ++k) {
        if (!t.is_observed(f, k)) {
          os << ",,,,0,,";
          continue;
        }
        for (int c = 0; c < 3; ++c) os << t.point(f, k)[c] << ",";
        os << "1,3,0.9,";
      }
      os << "1,0,0,0,1,0,0,0,1,0,0,0," << f << "\n";
    }
    write_text("pose3d_flipped.csv", text + os.str());
  }
  const std::string msg = read_then_write(flipped, KeypointFormat::anipose, rat_map());
  EXPECT_NE(msg.find("pose3d_flipped.csv: +z is not up: the paws' floor normal (towards the head) is ("), std::string::npos) << msg;
  EXPECT_NE(msg.find(", -1.00); up looks like -z"), std::string::npos) << msg;
  EXPECT_NE(msg.find("--up -z"), std::string::npos) << msg;
  EXPECT_NE(error_of([] { parse_up_axis("up"); }).find("unknown up axis 'up'"), std::string::npos);
}

TEST(IoKeypoints, FormatNamesAndDetection) {
  EXPECT_EQ(parse_keypoint_format("sleap"), KeypointFormat::sleap);
  EXPECT_EQ(format_name(KeypointFormat::dannce), "dannce");
  EXPECT_NE(error_of([] { parse_keypoint_format("c3d"); }).find("unknown keypoint format 'c3d'"), std::string::npos);
  EXPECT_EQ(parse_units("m"), Units::m);
  EXPECT_NE(error_of([] { parse_units("inch"); }).find("unknown units"), std::string::npos);
  EXPECT_NE(error_of([] { detect_keypoint_format(write_text("points.txt", "1 2 3\n")); }).find("cannot tell the keypoint format"),
            std::string::npos);
  EXPECT_NE(error_of([] { detect_keypoint_format(write_text("other.csv", "a,b,c\n")); }).find("other.csv:line 1: CSV header"),
            std::string::npos);
  EXPECT_NE(error_of([] { read_keypoints(temp_path("absent.csv")); }).find("no such file"), std::string::npos);
}

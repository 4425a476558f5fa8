// DANNCE predictions (save_data_AVG*.mat): `pred` [frames, 3, keypoints] (mm), `p_max` [frames, keypoints]
// (the peak of each keypoint's probability map), `sampleID` [1, frames] (the frame numbers). MAT v5 goes
// through libmatio; v7.3 (an HDF5 file behind a 512-byte header) through libhdf5 directly.
#include <matio.h>

#include <cmath>
#include <functional>
#include <optional>
#include <algorithm>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <memory>

#include "io/io_util.hpp"
#include "io/keypoint_readers.hpp"

namespace ratbody::io::detail {
namespace {

// matio reports through a log function; keep its last message for ours instead of letting it print.
thread_local std::string g_matio_message;
void matio_log(int, char* message) { g_matio_message = message ? message : ""; }

struct MatClose {
  void operator()(mat_t* m) const { Mat_Close(m); }
};
struct VarFree {
  void operator()(matvar_t* v) const { Mat_VarFree(v); }
};
using MatPtr = std::unique_ptr<mat_t, MatClose>;
using VarPtr = std::unique_ptr<matvar_t, VarFree>;

std::string matio_detail() { return g_matio_message.empty() ? "" : " (" + g_matio_message + ")"; }

std::string dims_text(const std::vector<size_t>& d) {
  std::string s;
  for (size_t i = 0; i < d.size(); ++i) s += (i ? " x " : "") + std::to_string(d[i]);
  return s;
}

struct MatArray {
  std::vector<size_t> dims;  // MATLAB's order
  std::vector<double> data;  // column-major
};

// A v7.3 variable straight from HDF5. MATLAB writes its column-major arrays as HDF5 datasets with the dims
// reversed (same bytes) and a MATLAB_class attribute; an array written by h5py without that attribute is
// row-major in the dims it shows, and is transposed here.
std::optional<MatArray> read_h5_variable(const std::string& path, hid_t file, const std::string& name) {
  if (!h5_exists(file, name)) return std::nullopt;
  H5Quiet quiet;
  H5Id ds(H5Dopen2(file, name.c_str(), H5P_DEFAULT), H5Dclose);
  if (!ds.ok()) fail(path, "variable " + name, "is not an HDF5 dataset (a struct or cell?), expected a numeric array");
  const auto h5dims = h5_dims(ds.get());
  MatArray a;
  std::vector<double> v = h5_read_doubles(path, ds.get(), "variable " + name);
  if (!h5_string_attribute(ds.get(), "MATLAB_class").empty()) {
    a.dims.assign(h5dims.rbegin(), h5dims.rend());
    a.data = std::move(v);
    return a;
  }
  a.dims.assign(h5dims.begin(), h5dims.end());
  a.data.resize(v.size());
  // Row-major index -> column-major index, any rank.
  std::vector<size_t> idx(a.dims.size(), 0);
  for (size_t r = 0; r < v.size(); ++r) {
    size_t c = 0, stride = 1;
    for (size_t i = 0; i < idx.size(); ++i) {
      c += idx[i] * stride;
      stride *= a.dims[i];
    }
    a.data[c] = v[r];
    for (size_t i = idx.size(); i-- > 0;) {
      if (++idx[i] < a.dims[i]) break;
      idx[i] = 0;
    }
  }
  return a;
}

// A real numeric variable as doubles in MATLAB's column-major order.
std::vector<double> to_doubles(const std::string& path, const matvar_t* v, const std::string& name) {
  if (v->isComplex) fail(path, "variable " + name, "is complex, expected real numbers");
  size_t n = 1;
  for (int i = 0; i < v->rank; ++i) n *= v->dims[i];
  if (n > 0 && !v->data) fail(path, "variable " + name, "has no data (truncated file?)" + matio_detail());
  std::vector<double> out(n);
  switch (v->class_type) {
    case MAT_C_DOUBLE: for (size_t i = 0; i < n; ++i) out[i] = static_cast<const double*>(v->data)[i]; break;
    case MAT_C_SINGLE: for (size_t i = 0; i < n; ++i) out[i] = static_cast<const float*>(v->data)[i]; break;
    case MAT_C_INT32: for (size_t i = 0; i < n; ++i) out[i] = static_cast<const int32_t*>(v->data)[i]; break;
    case MAT_C_UINT32: for (size_t i = 0; i < n; ++i) out[i] = static_cast<const uint32_t*>(v->data)[i]; break;
    case MAT_C_INT64: for (size_t i = 0; i < n; ++i) out[i] = static_cast<double>(static_cast<const int64_t*>(v->data)[i]); break;
    case MAT_C_UINT64: for (size_t i = 0; i < n; ++i) out[i] = static_cast<double>(static_cast<const uint64_t*>(v->data)[i]); break;
    default: fail(path, "variable " + name, "expected a numeric (double or single) array");
  }
  return out;
}

// A MAT v5 file is the 128-byte header and then data elements, each an 8-byte tag (type, byte count) and
// its bytes padded to 8 (compressed elements unpadded). Walking the tags finds a cut or garbled file that
// libmatio would read without complaint when the damage is past the variables asked for.
void check_v5_structure(const std::string& path, const std::string& bytes) {
  const bool swap = bytes[126] == 'M' && bytes[127] == 'I';
  if (!swap && !(bytes[126] == 'I' && bytes[127] == 'M'))
    fail(path, "byte 126", "bad endian indicator (expected 'IM' or 'MI'): garbled MAT header");
  auto u32 = [&](size_t at) {
    uint32_t v;
    std::memcpy(&v, bytes.data() + at, 4);
    return swap ? __builtin_bswap32(v) : v;
  };
  size_t at = 128;
  if (at == bytes.size()) fail(path, "", "holds no variables");
  while (at < bytes.size()) {
    if (bytes.size() - at < 8) fail(path, "byte " + std::to_string(at), "file ends inside a data element tag (truncated)");
    const uint32_t type = u32(at), n = u32(at + 4);
    if (type != 14 && type != 15)  // miMATRIX, miCOMPRESSED: the only top-level elements
      fail(path, "byte " + std::to_string(at), "data element of type " + std::to_string(type) +
                                                   " where a variable (miMATRIX or miCOMPRESSED) was expected: garbled file");
    const size_t end = at + 8 + n + (type == 14 ? (8 - n % 8) % 8 : 0);
    if (end > bytes.size() && !(type == 14 && at + 8 + n == bytes.size()))
      fail(path, "byte " + std::to_string(at), "variable of " + std::to_string(n) + " bytes runs past the end of the file (" +
                                                   std::to_string(bytes.size()) + " bytes): truncated");
    at = std::min(end, bytes.size());
  }
}

}  // namespace

KeypointTrack read_dannce_mat(const std::string& path, const KeypointMap* map, const KeypointReadOptions& o) {
  bool v73 = false;
  {
    std::ifstream probe(path, std::ios::binary);
    if (!probe) fail(path, "", "cannot open for reading");
    const std::string bytes((std::istreambuf_iterator<char>(probe)), std::istreambuf_iterator<char>());
    if (bytes.size() < 128 || bytes.compare(0, 6, "MATLAB") != 0)
      fail(path, "", "not a MATLAB .mat file (expected the 128-byte 'MATLAB 5.0 MAT-file' / 7.3 header; truncated or garbled)");
    const uint16_t version = static_cast<uint16_t>(static_cast<unsigned char>(bytes[124]) | static_cast<unsigned char>(bytes[125]) << 8);
    // v7.3 files are HDF5 after a 512-byte header (libhdf5 checks them as it opens); v5 files are checked here.
    v73 = version == 0x0200;
    if (!v73) check_v5_structure(path, bytes);
  }
  // A variable as MATLAB sees it: dims and column-major values; nullopt when the file has no such variable.
  std::function<std::optional<MatArray>(const std::string&)> load;
  MatPtr mat;
  H5Id h5;
  if (v73) {
    h5 = h5_open_read(path);
    load = [&](const std::string& name) { return read_h5_variable(path, h5.get(), name); };
  } else {
    Mat_LogInitFunc("ratbody", matio_log);
    g_matio_message.clear();
    mat.reset(Mat_Open(path.c_str(), MAT_ACC_RDONLY));
    if (!mat) fail(path, "", "libmatio cannot open it as a MAT file" + matio_detail());
    load = [&](const std::string& name) -> std::optional<MatArray> {
      VarPtr v(Mat_VarRead(mat.get(), name.c_str()));
      if (!v) return std::nullopt;
      MatArray a;
      for (int i = 0; i < v->rank; ++i) a.dims.push_back(v->dims[i]);
      a.data = to_doubles(path, v.get(), name);
      return a;
    };
  }
  const auto pred = load("pred");
  if (!pred) fail(path, "variable pred", "missing or unreadable (expected DANNCE predictions [frames, 3, keypoints])" + matio_detail());
  if (pred->dims.size() != 3 || pred->dims[1] != 3)
    fail(path, "variable pred", "is " + dims_text(pred->dims) + ", expected [frames, 3, keypoints]");
  const size_t F = pred->dims[0], K = pred->dims[2];
  const std::vector<double>& p = pred->data;

  std::vector<double> score;
  if (const auto pm = load("p_max")) {
    if (pm->dims.size() != 2 || pm->dims[0] != F || pm->dims[1] != K)
      fail(path, "variable p_max", "is " + dims_text(pm->dims) + ", expected [" + std::to_string(F) + ", " +
                                       std::to_string(K) + "] like pred");
    score = pm->data;
  } else if (o.min_score > 0) {
    fail(path, "variable p_max", "missing, but a minimum score was asked for");
  }
  std::vector<int> frames(F);
  if (const auto sid = load("sampleID")) {
    if (sid->dims.size() != 2 || sid->dims[0] * sid->dims[1] != F || (sid->dims[0] != 1 && sid->dims[1] != 1))
      fail(path, "variable sampleID", "is " + dims_text(sid->dims) + ", expected a vector of " + std::to_string(F) + " frame numbers");
    const auto& ids = sid->data;
    for (size_t f = 0; f < F; ++f) {
      if (!(ids[f] >= 0) || ids[f] != std::floor(ids[f]) || ids[f] > std::numeric_limits<int>::max())
        fail(path, "variable sampleID(" + std::to_string(f + 1) + ")", "expected a whole frame number >= 0");
      frames[f] = static_cast<int>(ids[f]);
    }
  } else {
    for (size_t f = 0; f < F; ++f) frames[f] = static_cast<int>(f);
  }

  KeypointTrack t;
  t.keypoint_names = names_from_map(path, map, K, "variable pred");
  t.frames = std::move(frames);
  t.xyz.resize(F * K * 3);
  t.observed.resize(F * K);
  for (size_t f = 0; f < F; ++f)
    for (size_t k = 0; k < K; ++k) {
      bool ok = true;
      float q[3];
      for (size_t c = 0; c < 3; ++c) {
        q[c] = static_cast<float>(p[f + F * (c + 3 * k)]);  // column-major [F, 3, K]
        ok = ok && std::isfinite(q[c]);
      }
      if (!score.empty() && o.min_score > 0 && !(score[f + F * k] >= o.min_score)) ok = false;
      t.observed[f * K + k] = ok;
      for (size_t c = 0; c < 3; ++c) t.xyz[(f * K + k) * 3 + c] = ok ? q[c] : std::numeric_limits<float>::quiet_NaN();
    }
  return t;
}

}  // namespace ratbody::io::detail

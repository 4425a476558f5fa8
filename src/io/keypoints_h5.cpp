// HDF5 keypoint files: sleap-anipose points3d.h5 and DeepLabCut's pandas HDFStore ("table" format).
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "io/io_util.hpp"
#include "io/keypoint_readers.hpp"

namespace ratbody::io::detail {
namespace {

std::string dims_text(const std::vector<hsize_t>& d) {
  std::string s = "[";
  for (size_t i = 0; i < d.size(); ++i) s += (i ? ", " : "") + std::to_string(d[i]);
  return s + "]";
}

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

}  // namespace

// sleap-anipose triangulate: `tracks` [frames, tracks, nodes, 3], NaN where a node was not triangulated.
// The file stores no node names: they come from the map (the SLEAP skeleton's node order).
KeypointTrack read_sleap_h5(const std::string& path, const KeypointMap* map, const KeypointReadOptions& o) {
  H5Id file = h5_open_read(path);
  H5Quiet quiet;
  if (!h5_exists(file.get(), "tracks")) fail(path, "dataset tracks", "missing (expected sleap-anipose points3d [frames, tracks, nodes, 3])");
  H5Id ds(H5Dopen2(file.get(), "tracks", H5P_DEFAULT), H5Dclose);
  if (!ds.ok()) fail(path, "dataset tracks", "cannot open (not a dataset?)");
  const auto d = h5_dims(ds.get());
  if (d.size() != 4 || d[3] != 3)
    fail(path, "dataset tracks", "is " + dims_text(d) + ", expected [frames, tracks, nodes, 3]");
  const size_t F = d[0], T = d[1], K = d[2];
  if (o.track < 0 || static_cast<size_t>(o.track) >= T)
    fail(path, "dataset tracks", "has " + std::to_string(T) + " track(s); track " + std::to_string(o.track) + " does not exist");
  const auto v = h5_read_doubles(path, ds.get(), "dataset tracks");
  KeypointTrack t;
  t.keypoint_names = names_from_map(path, map, K, "dataset tracks");
  t.frames.resize(F);
  t.xyz.resize(F * K * 3);
  t.observed.resize(F * K);
  for (size_t f = 0; f < F; ++f) {
    t.frames[f] = static_cast<int>(f);
    for (size_t k = 0; k < K; ++k) {
      const double* p = v.data() + ((f * T + o.track) * K + k) * 3;
      const bool ok = fits_float(p[0]) && fits_float(p[1]) && fits_float(p[2]);
      t.observed[f * K + k] = ok;
      for (int c = 0; c < 3; ++c) t.xyz[(f * K + k) * 3 + c] = ok ? static_cast<float>(p[c]) : kNaN;
    }
  }
  return t;
}

// DeepLabCut writes `df.to_hdf(path, "df_with_missing", format="table")`: a PyTables table
// /df_with_missing/table whose rows are {index: int64, values_block_0: float64[columns]}. The column
// MultiIndex (scorer / bodyparts / coords) is stored only as Python pickles, which this reader does not
// unpickle: the body part names come from the map's source_keypoints, and the columns are taken as DLC 3D
// writes them, x, y, z per body part in that order.
KeypointTrack read_dlc_h5(const std::string& path, const KeypointMap* map, const KeypointReadOptions&) {
  H5Id file = h5_open_read(path);
  H5Quiet quiet;
  if (!h5_exists(file.get(), "df_with_missing"))
    fail(path, "group df_with_missing", "missing (expected DeepLabCut's pandas key df_with_missing)");
  if (h5_exists(file.get(), "df_with_missing/block0_values"))
    fail(path, "group df_with_missing", "is a pandas 'fixed' format frame; only the 'table' format DeepLabCut writes is "
                                        "read (or export the CSV)");
  if (!h5_exists(file.get(), "df_with_missing/table"))
    fail(path, "dataset df_with_missing/table", "missing (expected a pandas 'table' format frame)");
  H5Id ds(H5Dopen2(file.get(), "df_with_missing/table", H5P_DEFAULT), H5Dclose);
  H5Id type(H5Dget_type(ds.get()), H5Tclose);
  if (H5Tget_class(type.get()) != H5T_COMPOUND)
    fail(path, "dataset df_with_missing/table", "expected a compound (PyTables table) dataset");
  const int ii = H5Tget_member_index(type.get(), "index"), vi = H5Tget_member_index(type.get(), "values_block_0");
  if (ii < 0 || vi < 0) fail(path, "dataset df_with_missing/table", "expected members index and values_block_0");
  if (H5Tget_member_index(type.get(), "values_block_1") >= 0)
    fail(path, "dataset df_with_missing/table", "has more than one values block (non-float columns): not a DeepLabCut 3D frame");
  H5Id vtype(H5Tget_member_type(type.get(), static_cast<unsigned>(vi)), H5Tclose);
  size_t ncol = 1;
  if (H5Tget_class(vtype.get()) == H5T_ARRAY) {
    const int r = H5Tget_array_ndims(vtype.get());
    if (r != 1) fail(path, "dataset df_with_missing/table", "values_block_0 is not a 1-D array");
    hsize_t n;
    H5Tget_array_dims2(vtype.get(), &n);
    ncol = n;
  } else if (H5Tget_class(vtype.get()) != H5T_FLOAT) {
    fail(path, "dataset df_with_missing/table", "values_block_0 is not floating point");
  }
  const auto d = h5_dims(ds.get());
  if (d.size() != 1) fail(path, "dataset df_with_missing/table", "expected a 1-D table");
  const size_t F = h5_checked_count(path, ds.get(), sizeof(int64_t) + ncol * sizeof(double), "dataset df_with_missing/table");
  if (ncol % 3 != 0)
    fail(path, "dataset df_with_missing/table", "values_block_0 has " + std::to_string(ncol) +
                                                     " columns, expected x, y, z per body part (a multiple of 3)");
  const size_t K = ncol / 3;
  KeypointTrack t;
  t.keypoint_names = names_from_map(path, map, K, "dataset df_with_missing/table");

  // Read the two members into a packed memory type.
  const size_t row_size = sizeof(int64_t) + ncol * sizeof(double);
  H5Id mem(H5Tcreate(H5T_COMPOUND, row_size), H5Tclose);
  H5Tinsert(mem.get(), "index", 0, H5T_NATIVE_INT64);
  const hsize_t n = ncol;
  H5Id arr(H5Tarray_create2(H5T_NATIVE_DOUBLE, 1, &n), H5Tclose);
  H5Tinsert(mem.get(), "values_block_0", sizeof(int64_t), ncol == 1 ? H5T_NATIVE_DOUBLE : arr.get());
  std::vector<unsigned char> buf(F * row_size);
  if (F > 0 && H5Dread(ds.get(), mem.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()) < 0)
    fail(path, "dataset df_with_missing/table", "cannot read its rows (truncated or damaged file)");
  t.frames.resize(F);
  t.xyz.resize(F * K * 3);
  t.observed.resize(F * K);
  for (size_t f = 0; f < F; ++f) {
    int64_t idx;
    std::memcpy(&idx, buf.data() + f * row_size, sizeof idx);
    if (idx < 0 || idx > std::numeric_limits<int>::max())
      fail(path, "dataset df_with_missing/table row " + std::to_string(f), "index " + std::to_string(idx) + " is not a frame number >= 0");
    t.frames[f] = static_cast<int>(idx);
    for (size_t k = 0; k < K; ++k) {
      double p[3];
      std::memcpy(p, buf.data() + f * row_size + sizeof(int64_t) + 3 * k * sizeof(double), sizeof p);
      const bool ok = fits_float(p[0]) && fits_float(p[1]) && fits_float(p[2]);
      t.observed[f * K + k] = ok;
      for (int c = 0; c < 3; ++c) t.xyz[(f * K + k) * 3 + c] = ok ? static_cast<float>(p[c]) : kNaN;
    }
  }
  return t;
}

}  // namespace ratbody::io::detail

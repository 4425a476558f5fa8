// Predicted surfaces out to CSV, HDF5 and PLY, and ratbody's own CSV and HDF5 back in.
#include "ratbody/io/surface.hpp"

#include "ratbody/atomic_file.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <ostream>
#include <set>
#include <unordered_map>

#include "io/io_util.hpp"
#include "ratbody/atomic_file.hpp"
#include "ratbody/geom/mesh_io.hpp"

namespace ratbody::io {
using detail::fail;
using detail::H5Id;
namespace fs = std::filesystem;

void check_surface(const SurfaceTrack& s, const std::string& what) {
  const size_t F = s.num_frames(), N = s.num_points();
  if (N == 0) fail(what, "", "a surface needs at least one point");
  if (F == 0) fail(what, "", "a surface needs at least one frame");
  if (s.xyz.size() != F * N * 3)
    fail(what, "", "xyz holds " + std::to_string(s.xyz.size()) + " values, expected frames × points × 3 = " +
                       std::to_string(F * N * 3));
  if (!s.valid.empty() && s.valid.size() != F * N)
    fail(what, "", "valid holds " + std::to_string(s.valid.size()) + " flags, expected frames × points = " + std::to_string(F * N));
  if (!s.spread_mm.empty() && s.spread_mm.size() != F * N)
    fail(what, "", "spread_mm holds " + std::to_string(s.spread_mm.size()) + " values, expected frames × points = " + std::to_string(F * N));
  std::set<std::string> names;
  for (const auto& n : s.point_names) {
    if (n.empty() || n.find_first_of(",\"\r\n") != std::string::npos)
      fail(what, "", "point name '" + n + "' is empty or holds a comma, quote or line break");
    if (!names.insert(n).second) fail(what, "", "point name '" + n + "' appears twice");
  }
  for (const auto& [name, value] : s.attributes)
    if (name.empty()) fail(what, "", "an attribute has an empty name");
  for (const auto& [name, values] : s.point_attributes) {
    if (name.empty()) fail(what, "", "a point attribute has an empty name");
    if (values.size() != N)
      fail(what, "", "point attribute " + name + " holds " + std::to_string(values.size()) + " values, expected one per point (" +
                         std::to_string(N) + ")");
  }
  std::set<int> frames;
  for (int f : s.frames) {
    if (f < 0) fail(what, "", "frame " + std::to_string(f) + " is negative");
    if (!frames.insert(f).second) fail(what, "", "frame " + std::to_string(f) + " appears twice");
  }
  for (size_t f = 0; f < F; ++f)
    for (size_t j = 0; j < N; ++j)
      if (s.is_valid(f, j))
        for (int c = 0; c < 3; ++c)
          if (!std::isfinite(s.xyz[(f * N + j) * 3 + c]))
            fail(what, "", "point " + s.point_names[j] + " of frame " + std::to_string(s.frames[f]) +
                               " is valid but not finite");
  if (!s.spread_mm.empty())
    for (size_t f = 0; f < F; ++f)
      for (size_t j = 0; j < N; ++j)
        if (s.is_valid(f, j) && !(std::isfinite(s.spread_mm[f * N + j]) && s.spread_mm[f * N + j] >= 0))
          fail(what, "", "the spread of point " + s.point_names[j] + " of frame " + std::to_string(s.frames[f]) +
                             " is not a finite number >= 0");
}

// ---- CSV -----------------------------------------------------------------------------------------------
namespace {

void append_float(std::string& out, float v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);  // shortest text that reads back to v
  out.append(buf, r.ptr);
}

}  // namespace

void write_surface_csv(const std::string& path, const SurfaceTrack& s) {
  check_surface(s, path);
  const size_t N = s.num_points();
  write_file_atomically(path, [&](std::ostream& os) {
    const bool spread = !s.spread_mm.empty();
    os << (spread ? "frame,point,x,y,z,spread_mm\n" : "frame,point,x,y,z\n");
    std::string row;
    for (size_t f = 0; f < s.num_frames(); ++f)
      for (size_t j = 0; j < N; ++j) {
        if (!s.is_valid(f, j)) continue;
        row = std::to_string(s.frames[f]);
        row += ',';
        row += s.point_names[j];
        for (int c = 0; c < 3; ++c) {
          row += ',';
          append_float(row, s.xyz[(f * N + j) * 3 + c]);
        }
        if (spread) {
          row += ',';
          append_float(row, s.spread_mm[f * N + j]);
        }
        row += '\n';
        os.write(row.data(), static_cast<std::streamsize>(row.size()));
      }
  });
}

SurfaceTrack read_surface_csv(const std::string& path, const std::vector<std::string>& point_names) {
  using detail::where_csv;
  const auto lines = detail::read_lines(path);
  if (lines.empty() || (lines[0] != "frame,point,x,y,z" && lines[0] != "frame,point,x,y,z,spread_mm"))
    fail(path, "line 1", "expected the header 'frame,point,x,y,z' (or 'frame,point,x,y,z,spread_mm')");
  const bool spread = lines[0] == "frame,point,x,y,z,spread_mm";
  const size_t columns = spread ? 6 : 5;
  SurfaceTrack s;
  std::unordered_map<std::string, size_t> index;
  const bool fixed = !point_names.empty();
  for (const auto& n : point_names) {
    if (!index.emplace(n, s.point_names.size()).second) throw InputError("read_surface_csv: point name '" + n + "' given twice");
    s.point_names.push_back(n);
  }
  struct Row {
    size_t frame_index, point, line;
    float p[3], spread;
  };
  std::vector<Row> rows;
  std::unordered_map<int, size_t> frame_index;
  for (size_t i = 1; i < lines.size(); ++i) {
    const size_t ln = i + 1;
    if (lines[i].empty()) {
      if (i + 1 == lines.size()) break;
      fail(path, where_csv(ln, 0), "empty line");
    }
    const auto fields = detail::split_commas(lines[i]);
    if (fields.size() != columns)
      fail(path, where_csv(ln, 0), "has " + std::to_string(fields.size()) + " fields, expected " + std::to_string(columns) + " (" + lines[0] + ")");
    long frame;
    if (!detail::parse_int(fields[0], frame) || frame < 0 || frame > std::numeric_limits<int>::max())
      fail(path, where_csv(ln, 1, "frame"), "expected an integer frame >= 0, got '" + fields[0] + "'");
    if (fields[1].empty()) fail(path, where_csv(ln, 2, "point"), "empty point name");
    auto it = index.find(fields[1]);
    if (it == index.end()) {
      if (fixed) fail(path, where_csv(ln, 2, "point"), "point '" + fields[1] + "' is not one of the expected names");
      it = index.emplace(fields[1], s.point_names.size()).first;
      s.point_names.push_back(fields[1]);
    }
    Row r;
    r.point = it->second;
    for (int c = 0; c < 3; ++c) {
      const std::string& t = fields[2 + c];
      const auto res = std::from_chars(t.data(), t.data() + t.size(), r.p[c]);
      if (t.empty() || res.ec != std::errc() || res.ptr != t.data() + t.size() || !std::isfinite(r.p[c]))
        fail(path, where_csv(ln, 3 + c, std::string(1, "xyz"[c])), "expected a finite number, got '" + t + "'");
    }
    r.spread = 0;
    if (spread) {
      const std::string& t = fields[5];
      const auto res = std::from_chars(t.data(), t.data() + t.size(), r.spread);
      if (t.empty() || res.ec != std::errc() || res.ptr != t.data() + t.size() || !std::isfinite(r.spread) || r.spread < 0)
        fail(path, where_csv(ln, 6, "spread_mm"), "expected a finite number >= 0, got '" + t + "'");
    }
    const int fr = static_cast<int>(frame);
    auto [fit, fresh] = frame_index.emplace(fr, s.frames.size());
    if (fresh) s.frames.push_back(fr);
    r.frame_index = fit->second;
    r.line = ln;
    rows.push_back(r);
  }
  if (s.frames.empty()) fail(path, "", "holds no rows");
  const size_t F = s.frames.size(), N = s.point_names.size();
  s.xyz.assign(F * N * 3, std::numeric_limits<float>::quiet_NaN());
  s.valid.assign(F * N, 0);
  if (spread) s.spread_mm.assign(F * N, std::numeric_limits<float>::quiet_NaN());
  for (const auto& r : rows) {
    if (s.valid[r.frame_index * N + r.point])
      fail(path, where_csv(r.line, 0), "point '" + s.point_names[r.point] + "' appears twice in frame " +
                                           std::to_string(s.frames[r.frame_index]));
    s.valid[r.frame_index * N + r.point] = 1;
    for (int c = 0; c < 3; ++c) s.xyz[(r.frame_index * N + r.point) * 3 + c] = r.p[c];
    if (spread) s.spread_mm[r.frame_index * N + r.point] = r.spread;
  }
  if (rows.size() == F * N) s.valid.clear();
  return s;
}

// ---- HDF5 ----------------------------------------------------------------------------------------------
namespace {

void h5_check(herr_t status, const std::string& path, const std::string& what) {
  if (status < 0) fail(path, "", "HDF5 failed to write " + what);
}

H5Id h5_vlen_string_type() {
  H5Id t(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(t.get(), H5T_VARIABLE);
  H5Tset_cset(t.get(), H5T_CSET_UTF8);
  return t;
}

template <class T>
void h5_write_dataset(hid_t file, const std::string& path, const char* name, hid_t file_type, hid_t mem_type,
                      const std::vector<hsize_t>& dims, const T* data) {
  H5Id space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose);
  // No modification times in the object headers: the same surface makes the same bytes (a resumed run of
  // ratbody predict is compared byte for byte with one never interrupted).
  H5Id dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
  H5Pset_obj_track_times(dcpl.get(), false);
  H5Id ds(H5Dcreate2(file, name, file_type, space.get(), H5P_DEFAULT, dcpl.get(), H5P_DEFAULT), H5Dclose);
  if (!ds.ok()) fail(path, "", std::string("HDF5 cannot create dataset ") + name);
  h5_check(H5Dwrite(ds.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), path, name);
  if (std::string(name) == "points" || std::string(name) == "spread_mm") {
    H5Id st = h5_vlen_string_type();
    H5Id as(H5Screate(H5S_SCALAR), H5Sclose);
    H5Id a(H5Acreate2(ds.get(), "units", st.get(), as.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
    const char* mm = "mm";
    h5_check(a.ok() ? H5Awrite(a.get(), st.get(), &mm) : -1, path, "the units attribute");
  }
}

// Each of `point_attributes` as a string-array attribute [N] of the dataset point_names (SurfaceTrack::point_attributes).
void write_point_attributes(hid_t file, const std::string& path, const std::map<std::string, std::vector<std::string>>& point_attributes) {
  if (point_attributes.empty()) return;
  H5Id names(H5Dopen2(file, "point_names", H5P_DEFAULT), H5Dclose);
  if (!names.ok()) fail(path, "", "HDF5 cannot open dataset point_names for its attributes");
  H5Id st = h5_vlen_string_type();
  for (const auto& [name, values] : point_attributes) {
    const hsize_t n = values.size();
    H5Id as(H5Screate_simple(1, &n, nullptr), H5Sclose);
    H5Id a(H5Acreate2(names.get(), name.c_str(), st.get(), as.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
    std::vector<const char*> v;
    for (const auto& x : values) v.push_back(x.c_str());
    h5_check(a.ok() ? H5Awrite(a.get(), st.get(), v.data()) : -1, path, "the point_names attribute " + name);
  }
}

void write_h5_body(const std::string& tmp, const std::string& path, const SurfaceTrack& s) {
  H5Id fcpl(H5Pcreate(H5P_FILE_CREATE), H5Pclose);
  H5Pset_obj_track_times(fcpl.get(), false);  // the root group's times too
  H5Id file(H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, fcpl.get(), H5P_DEFAULT), H5Fclose);
  if (!file.ok()) fail(path, "", "cannot create " + tmp);
  const hsize_t F = s.num_frames(), N = s.num_points();
  h5_write_dataset(file.get(), path, "points", H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, {F, N, 3}, s.xyz.data());
  std::vector<const char*> names;
  for (const auto& n : s.point_names) names.push_back(n.c_str());
  H5Id st = h5_vlen_string_type();
  h5_write_dataset(file.get(), path, "point_names", st.get(), st.get(), {N}, names.data());
  h5_write_dataset(file.get(), path, "frames", H5T_STD_I32LE, H5T_NATIVE_INT, {F}, s.frames.data());
  if (!s.valid.empty())
    h5_write_dataset(file.get(), path, "valid", H5T_STD_U8LE, H5T_NATIVE_UINT8, {F, N}, s.valid.data());
  if (!s.spread_mm.empty())
    h5_write_dataset(file.get(), path, "spread_mm", H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, {F, N}, s.spread_mm.data());
  for (const auto& [name, value] : s.attributes) {
    H5Id as(H5Screate(H5S_SCALAR), H5Sclose);
    H5Id a(H5Acreate2(file.get(), name.c_str(), st.get(), as.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
    const char* v = value.c_str();
    h5_check(a.ok() ? H5Awrite(a.get(), st.get(), &v) : -1, path, "the attribute " + name);
  }
  write_point_attributes(file.get(), path, s.point_attributes);
  h5_check(H5Fflush(file.get(), H5F_SCOPE_GLOBAL), path, "the file");
  file.reset();
}

}  // namespace

void write_surface_h5(const std::string& path, const SurfaceTrack& s) {
  check_surface(s, path);
  write_file_atomically_via(path, [&](const std::string& tmp) {
    detail::H5Quiet quiet;
    write_h5_body(tmp, path, s);
    return true;
  });
}

// ---- streamed: surface.csv and surface.h5 a chunk at a time -------------------------------------------
struct SurfaceStreamWriter::Impl {
  std::string csv_path, h5_path, csv_tmp, h5_tmp;
  std::vector<std::string> names;
  std::vector<int> frames;
  std::vector<uint8_t> predicted;  // per frame: the valid dataset is made from it at finish
  bool spread = false, finished = false;
  size_t next = 0;  // the first frame not yet added
  std::ofstream csv;
  H5Id file, points, spread_ds;

  void write_rows(size_t first, size_t count, hid_t ds, size_t width, const std::vector<float>& v) {
    const hsize_t N = names.size();
    std::vector<hsize_t> start{first, 0}, size{count, N};
    if (width == 3) start.push_back(0), size.push_back(3);
    H5Id fs(H5Dget_space(ds), H5Sclose);
    H5Id ms(H5Screate_simple(static_cast<int>(size.size()), size.data(), nullptr), H5Sclose);
    h5_check(H5Sselect_hyperslab(fs.get(), H5S_SELECT_SET, start.data(), nullptr, size.data(), nullptr), h5_path, "a chunk");
    h5_check(H5Dwrite(ds, H5T_NATIVE_FLOAT, ms.get(), fs.get(), H5P_DEFAULT, v.data()), h5_path, "a chunk");
  }
  H5Id make_dataset(const char* name, hid_t type, const std::vector<hsize_t>& dims) {
    H5Id space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose);
    H5Id dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
    H5Pset_obj_track_times(dcpl.get(), false);  // the same surface, the same bytes (as h5_write_dataset)
    H5Id ds(H5Dcreate2(file.get(), name, type, space.get(), H5P_DEFAULT, dcpl.get(), H5P_DEFAULT), H5Dclose);
    if (!ds.ok()) fail(h5_path, "", std::string("HDF5 cannot create dataset ") + name);
    return ds;
  }
  void units(hid_t ds) {
    H5Id st = h5_vlen_string_type();
    H5Id as(H5Screate(H5S_SCALAR), H5Sclose);
    H5Id a(H5Acreate2(ds, "units", st.get(), as.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
    const char* mm = "mm";
    h5_check(a.ok() ? H5Awrite(a.get(), st.get(), &mm) : -1, h5_path, "the units attribute");
  }
  void remove_temporaries() {
    csv.close();
    spread_ds.reset(), points.reset(), file.reset();
    std::error_code ec;
    fs::remove(csv_tmp, ec), fs::remove(h5_tmp, ec);
  }
};

SurfaceStreamWriter::SurfaceStreamWriter(const std::string& csv_path, const std::string& h5_path, std::vector<std::string> point_names,
                                         std::vector<int> frames, bool spread)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.csv_path = csv_path, m.h5_path = h5_path, m.csv_tmp = temporary_path(csv_path), m.h5_tmp = temporary_path(h5_path);
  m.names = std::move(point_names), m.frames = std::move(frames), m.spread = spread;
  m.predicted.assign(m.frames.size(), 0);
  SurfaceTrack shape;  // the names checked as check_surface checks a track's (on one frame: no session-sized array)
  shape.point_names = m.names, shape.frames = {0}, shape.xyz.assign(m.names.size() * 3, 0.0f);
  check_surface(shape, csv_path);
  if (m.frames.empty()) fail(csv_path, "", "a surface needs at least one frame");
  std::vector<int> sorted = m.frames;
  std::sort(sorted.begin(), sorted.end());
  if (sorted.front() < 0) fail(csv_path, "", "frame " + std::to_string(sorted.front()) + " is negative");
  if (const auto twice = std::adjacent_find(sorted.begin(), sorted.end()); twice != sorted.end())
    fail(csv_path, "", "frame " + std::to_string(*twice) + " appears twice");
  m.csv.open(m.csv_tmp, std::ios::binary | std::ios::trunc);
  if (!m.csv) fail(csv_path, "", "cannot create " + m.csv_tmp);
  m.csv << (spread ? "frame,point,x,y,z,spread_mm\n" : "frame,point,x,y,z\n");
  detail::H5Quiet quiet;
  H5Id fcpl(H5Pcreate(H5P_FILE_CREATE), H5Pclose);
  H5Pset_obj_track_times(fcpl.get(), false);
  m.file = H5Id(H5Fcreate(m.h5_tmp.c_str(), H5F_ACC_TRUNC, fcpl.get(), H5P_DEFAULT), H5Fclose);
  if (!m.file.ok()) {
    m.remove_temporaries();
    fail(h5_path, "", "cannot create " + m.h5_tmp);
  }
  try {
    const hsize_t F = m.frames.size(), N = m.names.size();
    m.points = m.make_dataset("points", H5T_IEEE_F32LE, {F, N, 3});
    m.units(m.points.get());
    std::vector<const char*> names;
    for (const auto& n : m.names) names.push_back(n.c_str());
    H5Id st = h5_vlen_string_type();
    H5Id nd = m.make_dataset("point_names", st.get(), {N});
    h5_check(H5Dwrite(nd.get(), st.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, names.data()), h5_path, "point_names");
    H5Id fd = m.make_dataset("frames", H5T_STD_I32LE, {F});
    h5_check(H5Dwrite(fd.get(), H5T_NATIVE_INT, H5S_ALL, H5S_ALL, H5P_DEFAULT, m.frames.data()), h5_path, "frames");
    if (spread) {
      m.spread_ds = m.make_dataset("spread_mm", H5T_IEEE_F32LE, {F, N});
      m.units(m.spread_ds.get());
    }
  } catch (...) {
    m.remove_temporaries();
    throw;
  }
}

SurfaceStreamWriter::~SurfaceStreamWriter() {
  if (impl_ && !impl_->finished) impl_->remove_temporaries();
}

void SurfaceStreamWriter::add(size_t first, size_t count, const std::vector<float>& xyz, const std::vector<float>& spread,
                              const std::vector<uint8_t>& predicted) {
  Impl& m = *impl_;
  const size_t N = m.names.size();
  if (m.finished || first != m.next || first + count > m.frames.size() || xyz.size() != count * N * 3 || predicted.size() != count ||
      spread.size() != (m.spread ? count * N : 0))
    fail(m.csv_path, "", "a chunk of frames " + std::to_string(first) + " + " + std::to_string(count) + " out of order or of the wrong size");
  for (size_t k = 0; k < count; ++k)  // the whole chunk checked before any of it is written
    for (size_t j = 0; j < N && predicted[k]; ++j) {
      const float* p = &xyz[(k * N + j) * 3];
      if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2]) || (m.spread && !(std::isfinite(spread[k * N + j]) && spread[k * N + j] >= 0)))
        fail(m.csv_path, "frame " + std::to_string(m.frames[first + k]), "point " + m.names[j] + " is not finite");
    }
  std::string row;
  for (size_t k = 0; k < count; ++k) {
    m.predicted[first + k] = predicted[k] ? 1 : 0;
    if (!predicted[k]) continue;
    for (size_t j = 0; j < N; ++j) {
      const float* p = &xyz[(k * N + j) * 3];
      row = std::to_string(m.frames[first + k]);
      row += ',';
      row += m.names[j];
      for (int c = 0; c < 3; ++c) {
        row += ',';
        append_float(row, p[c]);
      }
      if (m.spread) {
        row += ',';
        append_float(row, spread[k * N + j]);
      }
      row += '\n';
      m.csv.write(row.data(), static_cast<std::streamsize>(row.size()));
    }
  }
  if (!m.csv) fail(m.csv_path, "", "cannot write " + m.csv_tmp + " (disk full?)");
  detail::H5Quiet quiet;
  if (count > 0) {
    m.write_rows(first, count, m.points.get(), 3, xyz);
    if (m.spread) m.write_rows(first, count, m.spread_ds.get(), 1, spread);
  }
  m.next = first + count;
}

void SurfaceStreamWriter::finish(const std::map<std::string, std::string>& attributes,
                                 const std::map<std::string, std::vector<std::string>>& point_attributes) {
  Impl& m = *impl_;
  if (m.finished || m.next != m.frames.size())
    fail(m.csv_path, "", "finished after " + std::to_string(m.next) + " of " + std::to_string(m.frames.size()) + " frames");
  const size_t N = m.names.size();
  for (const auto& [name, values] : point_attributes)
    if (name.empty() || values.size() != N)
      fail(m.h5_path, "", "point attribute '" + name + "' holds " + std::to_string(values.size()) + " values, expected one per point (" +
                              std::to_string(N) + ")");
  m.csv.flush();
  if (!m.csv) fail(m.csv_path, "", "cannot write " + m.csv_tmp + " (disk full?)");
  m.csv.close();
  detail::H5Quiet quiet;
  if (std::find(m.predicted.begin(), m.predicted.end(), uint8_t{0}) != m.predicted.end()) {
    const hsize_t F = m.frames.size();
    H5Id vd = m.make_dataset("valid", H5T_STD_U8LE, {F, N});
    std::vector<uint8_t> rows;
    for (size_t f0 = 0; f0 < m.frames.size(); f0 += 4096) {  // a few MB at a time
      const size_t n = std::min<size_t>(4096, m.frames.size() - f0);
      rows.assign(n * N, 0);
      for (size_t k = 0; k < n; ++k) std::fill_n(rows.begin() + static_cast<std::ptrdiff_t>(k * N), N, m.predicted[f0 + k]);
      hsize_t start[2] = {f0, 0}, size[2] = {n, N};
      H5Id fs(H5Dget_space(vd.get()), H5Sclose);
      H5Id ms(H5Screate_simple(2, size, nullptr), H5Sclose);
      h5_check(H5Sselect_hyperslab(fs.get(), H5S_SELECT_SET, start, nullptr, size, nullptr), m.h5_path, "valid");
      h5_check(H5Dwrite(vd.get(), H5T_NATIVE_UINT8, ms.get(), fs.get(), H5P_DEFAULT, rows.data()), m.h5_path, "valid");
    }
  }
  H5Id st = h5_vlen_string_type();
  for (const auto& [name, value] : attributes) {
    H5Id as(H5Screate(H5S_SCALAR), H5Sclose);
    H5Id a(H5Acreate2(m.file.get(), name.c_str(), st.get(), as.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
    const char* v = value.c_str();
    h5_check(a.ok() ? H5Awrite(a.get(), st.get(), &v) : -1, m.h5_path, "the attribute " + name);
  }
  write_point_attributes(m.file.get(), m.h5_path, point_attributes);
  h5_check(H5Fflush(m.file.get(), H5F_SCOPE_GLOBAL), m.h5_path, "the file");
  m.spread_ds.reset(), m.points.reset(), m.file.reset();
  std::error_code ec;
  fs::rename(m.csv_tmp, m.csv_path, ec);
  if (ec) fail(m.csv_path, "", "cannot rename " + m.csv_tmp + " onto it: " + ec.message());
  fs::rename(m.h5_tmp, m.h5_path, ec);
  if (ec) fail(m.h5_path, "", "cannot rename " + m.h5_tmp + " onto it: " + ec.message());
  m.finished = true;
}

SurfaceTrack read_surface_h5(const std::string& path) {
  H5Id file = detail::h5_open_read(path);
  detail::H5Quiet quiet;
  auto open = [&](const char* name, bool required) {
    if (!detail::h5_exists(file.get(), name)) {
      if (required) fail(path, std::string("dataset ") + name, "missing (expected points, point_names, frames)");
      return H5Id();
    }
    H5Id ds(H5Dopen2(file.get(), name, H5P_DEFAULT), H5Dclose);
    if (!ds.ok()) fail(path, std::string("dataset ") + name, "cannot open (not a dataset?)");
    return ds;
  };
  H5Id points = open("points", true), names = open("point_names", true), frames = open("frames", true),
       valid = open("valid", false), spread = open("spread_mm", false);
  const auto d = detail::h5_dims(points.get());
  if (d.size() != 3 || d[2] != 3) fail(path, "dataset points", "expected [frames, points, 3]");
  const size_t F = d[0], N = d[1];
  SurfaceTrack s;
  {
    H5Id t(H5Dget_type(points.get()), H5Tclose);
    if (H5Tget_class(t.get()) != H5T_FLOAT || H5Tget_size(t.get()) != 4)
      fail(path, "dataset points", "expected float32 values");
    s.xyz.resize(detail::h5_checked_count(path, points.get(), sizeof(float), "dataset points"));
    if (!s.xyz.empty() && H5Dread(points.get(), H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, s.xyz.data()) < 0)
      fail(path, "dataset points", "cannot read (truncated or damaged file)");
  }
  {
    const auto dn = detail::h5_dims(names.get());
    if (dn.size() != 1 || dn[0] != N) fail(path, "dataset point_names", "expected " + std::to_string(N) + " names like points");
    H5Id t(H5Dget_type(names.get()), H5Tclose);
    if (H5Tget_class(t.get()) != H5T_STRING || H5Tis_variable_str(t.get()) <= 0)
      fail(path, "dataset point_names", "expected variable-length strings");
    H5Id mem = h5_vlen_string_type();
    std::vector<char*> raw(N, nullptr);
    if (N > 0 && H5Dread(names.get(), mem.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, raw.data()) < 0)
      fail(path, "dataset point_names", "cannot read (truncated or damaged file)");
    for (char* r : raw) {
      s.point_names.emplace_back(r ? r : "");
      H5free_memory(r);
    }
  }
  {
    const auto df = detail::h5_dims(frames.get());
    if (df.size() != 1 || df[0] != F) fail(path, "dataset frames", "expected " + std::to_string(F) + " frame numbers like points");
    H5Id t(H5Dget_type(frames.get()), H5Tclose);
    if (H5Tget_class(t.get()) != H5T_INTEGER) fail(path, "dataset frames", "expected integers");
    s.frames.resize(F);
    if (F > 0 && H5Dread(frames.get(), H5T_NATIVE_INT, H5S_ALL, H5S_ALL, H5P_DEFAULT, s.frames.data()) < 0)
      fail(path, "dataset frames", "cannot read (truncated or damaged file)");
  }
  if (valid.ok()) {
    const auto dv = detail::h5_dims(valid.get());
    if (dv.size() != 2 || dv[0] != F || dv[1] != N) fail(path, "dataset valid", "expected [frames, points] like points");
    H5Id t(H5Dget_type(valid.get()), H5Tclose);
    if (H5Tget_class(t.get()) != H5T_INTEGER) fail(path, "dataset valid", "expected integers (uint8)");
    s.valid.resize(F * N);
    if (F * N > 0 && H5Dread(valid.get(), H5T_NATIVE_UINT8, H5S_ALL, H5S_ALL, H5P_DEFAULT, s.valid.data()) < 0)
      fail(path, "dataset valid", "cannot read (truncated or damaged file)");
    for (uint8_t& v : s.valid)
      if (v > 1) fail(path, "dataset valid", "expected 0 or 1 flags");
  }
  if (spread.ok()) {
    const auto ds = detail::h5_dims(spread.get());
    if (ds.size() != 2 || ds[0] != F || ds[1] != N) fail(path, "dataset spread_mm", "expected [frames, points] like points");
    H5Id t(H5Dget_type(spread.get()), H5Tclose);
    if (H5Tget_class(t.get()) != H5T_FLOAT || H5Tget_size(t.get()) != 4) fail(path, "dataset spread_mm", "expected float32 values");
    s.spread_mm.resize(F * N);
    if (F * N > 0 && H5Dread(spread.get(), H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, s.spread_mm.data()) < 0)
      fail(path, "dataset spread_mm", "cannot read (truncated or damaged file)");
  }
  if (detail::h5_string_attribute(points.get(), "units") != "mm")
    fail(path, "dataset points", "attribute units is not \"mm\"");
  // The root group's string attributes (what the surface is).
  std::vector<std::string> attribute_names;
  H5Aiterate2(
      file.get(), H5_INDEX_NAME, H5_ITER_INC, nullptr,
      [](hid_t, const char* name, const H5A_info_t*, void* out) -> herr_t {
        static_cast<std::vector<std::string>*>(out)->emplace_back(name);
        return 0;
      },
      &attribute_names);
  for (const auto& n : attribute_names) s.attributes[n] = detail::h5_string_attribute(file.get(), n);
  // point_names' string-array attributes of one value per point (what each point is).
  std::vector<std::string> point_attribute_names;
  H5Aiterate2(
      names.get(), H5_INDEX_NAME, H5_ITER_INC, nullptr,
      [](hid_t, const char* name, const H5A_info_t*, void* out) -> herr_t {
        static_cast<std::vector<std::string>*>(out)->emplace_back(name);
        return 0;
      },
      &point_attribute_names);
  for (const auto& n : point_attribute_names) {
    H5Id a(H5Aopen(names.get(), n.c_str(), H5P_DEFAULT), H5Aclose);
    H5Id t(H5Aget_type(a.get()), H5Tclose), sp(H5Aget_space(a.get()), H5Sclose);
    if (!a.ok() || H5Tget_class(t.get()) != H5T_STRING || H5Tis_variable_str(t.get()) <= 0 || H5Sget_simple_extent_ndims(sp.get()) != 1 ||
        H5Sget_simple_extent_npoints(sp.get()) != static_cast<hssize_t>(N))
      fail(path, "dataset point_names", "attribute " + n + " is not " + std::to_string(N) + " variable-length strings, one per point");
    H5Id mem = h5_vlen_string_type();
    std::vector<char*> raw(N, nullptr);
    if (N > 0 && H5Aread(a.get(), mem.get(), raw.data()) < 0) fail(path, "dataset point_names", "cannot read attribute " + n);
    auto& values = s.point_attributes[n];
    for (char* r : raw) {
      values.emplace_back(r ? r : "");
      H5free_memory(r);
    }
  }
  check_surface(s, path);
  return s;
}

// ---- PLY -----------------------------------------------------------------------------------------------
std::string surface_ply_path(const std::string& dir, const std::string& prefix, int frame) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "_%06d.ply", frame);
  return (fs::path(dir) / (prefix + buf)).string();
}

namespace {

template <class MakeMesh>
std::vector<std::string> write_ply_frames(const std::string& dir, const std::string& prefix, const SurfaceTrack& s,
                                          MakeMesh make) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir)) fail(dir, "", "cannot create the output directory: " + ec.message());
  std::vector<std::string> written;
  try {
    for (size_t f = 0; f < s.num_frames(); ++f) {
      const std::string p = surface_ply_path(dir, prefix, s.frames[f]);
      geom::write_ply(p, make(f));
      written.push_back(p);
    }
  } catch (...) {
    for (const auto& p : written) std::remove(p.c_str());  // all frames or none
    throw;
  }
  return written;
}

}  // namespace

std::vector<std::string> write_surface_ply_points(const std::string& dir, const std::string& prefix,
                                                  const SurfaceTrack& s) {
  check_surface(s, dir);
  const size_t N = s.num_points();
  return write_ply_frames(dir, prefix, s, [&](size_t f) {
    geom::Mesh m;
    int n = 0;
    for (size_t j = 0; j < N; ++j) n += s.is_valid(f, j);
    m.V.resize(n, 3);
    m.F.resize(0, 3);
    int i = 0;
    for (size_t j = 0; j < N; ++j)
      if (s.is_valid(f, j)) {
        for (int c = 0; c < 3; ++c) m.V(i, c) = s.xyz[(f * N + j) * 3 + c];
        ++i;
      }
    return m;
  });
}

std::vector<std::string> write_surface_ply_meshes(const std::string& dir, const std::string& prefix,
                                                  const SurfaceTrack& s, const std::vector<int>& faces) {
  check_surface(s, dir);
  const size_t N = s.num_points();
  if (faces.empty() || faces.size() % 3 != 0)
    fail(dir, "", "faces hold " + std::to_string(faces.size()) + " indices, expected 3 per triangle");
  for (size_t i = 0; i < faces.size(); ++i)
    if (faces[i] < 0 || static_cast<size_t>(faces[i]) >= N)
      fail(dir, "", "face " + std::to_string(i / 3) + " has point index " + std::to_string(faces[i]) +
                        " out of range [0, " + std::to_string(N) + ")");
  for (size_t k = 0; k < s.xyz.size(); ++k)
    if (!std::isfinite(s.xyz[k]))
      fail(dir, "", "point " + s.point_names[(k / 3) % N] + " of frame " + std::to_string(s.frames[k / 3 / N]) +
                        " is not finite: a mesh keeps every vertex, so every point needs a position");
  return write_ply_frames(dir, prefix, s, [&](size_t f) {
    geom::Mesh m;
    m.V.resize(static_cast<Eigen::Index>(N), 3);
    for (size_t j = 0; j < N; ++j)
      for (int c = 0; c < 3; ++c) m.V(j, c) = s.xyz[(f * N + j) * 3 + c];
    std::vector<int> kept;
    for (size_t t = 0; t < faces.size(); t += 3)
      if (s.is_valid(f, faces[t]) && s.is_valid(f, faces[t + 1]) && s.is_valid(f, faces[t + 2]))
        kept.insert(kept.end(), faces.begin() + t, faces.begin() + t + 3);
    m.F.resize(static_cast<Eigen::Index>(kept.size() / 3), 3);
    for (size_t t = 0; t < kept.size(); ++t) m.F(t / 3, t % 3) = kept[t];
    return m;
  });
}

}  // namespace ratbody::io

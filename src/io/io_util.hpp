// Helpers shared by the io readers and writers (internal): error messages, strict number parsing, CSV lines,
// HDF5 handles that close themselves, and the write-to-temporary-then-rename step.
#pragma once
#include <hdf5.h>

#include <cerrno>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

#include "ratbody/error.hpp"

namespace ratbody::io::detail {

[[noreturn]] inline void fail(const std::string& path, const std::string& where, const std::string& what) {
  throw InputError(path + (where.empty() ? "" : ":" + where) + ": " + what);
}

// A whole decimal number (strtod syntax, nothing left over); NaN / inf spelled out are refused here.
inline bool parse_double(const std::string& s, double& out) {
  if (s.empty()) return false;
  errno = 0;
  char* end = nullptr;
  out = std::strtod(s.c_str(), &end);
  return errno == 0 && end == s.c_str() + s.size() && std::isfinite(out);
}

// "a, b, c"
template <class Names>
std::string join(const Names& names) {
  std::string out;
  for (const auto& n : names) {
    if (!out.empty()) out += ", ";
    out += n;
  }
  return out;
}

inline bool is_nan_text(const std::string& s) { return s == "nan" || s == "NaN" || s == "NAN"; }
// "inf", "-Infinity", ... as strtod spells infinity (pandas writes "inf" and "-inf").
inline bool is_inf_text(const std::string& s) {
  std::string t = s.substr(!s.empty() && (s[0] == '-' || s[0] == '+'));
  for (char& c : t) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return t == "inf" || t == "infinity";
}
// A coordinate a point keeps: finite once stored as float (a finite double past float's range becomes inf).
inline bool fits_float(double v) { return std::fabs(v) <= 3.4028234663852886e38; }

inline bool parse_int(const std::string& s, long& out) {
  if (s.empty()) return false;
  errno = 0;
  char* end = nullptr;
  out = std::strtol(s.c_str(), &end, 10);
  return errno == 0 && end == s.c_str() + s.size();
}

// A CSV file as lines (without the line break; a trailing CR is dropped). A file that does not end with a
// line break was cut short and is an InputError naming its last line; a file with NUL bytes is not text.
std::vector<std::string> read_lines(const std::string& path);

// The same lines one at a time, for files too large to hold (a 1,000,000-frame CSV): opening checks the whole file
// as read_lines does (a directory, unreadable, NUL bytes, no final line break: the same errors) by reading it
// through once in blocks; then next() gives each line in turn, back() hands the last one back to be read again.
class LineReader {
 public:
  explicit LineReader(const std::string& path);
  bool next(std::string& line);  // false after the last line
  void back() { again_ = true, --number_; }
  size_t line_number() const { return number_; }  // 1-based number of the line next() gave last

 private:
  std::ifstream in_;
  std::string last_;
  bool again_ = false, have_last_ = false;
  size_t number_ = 0;
};
std::vector<std::string> split_commas(const std::string& line);
// "line 12, column 3 (nose_x)"
std::string where_csv(size_t line, size_t column, const std::string& header = "");


// ---- HDF5 ---------------------------------------------------------------------------------------------
// Silences libhdf5's error printing while alive (the readers report errors themselves).
class H5Quiet {
 public:
  H5Quiet() {
    H5Eget_auto2(H5E_DEFAULT, &func_, &data_);
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  }
  ~H5Quiet() { H5Eset_auto2(H5E_DEFAULT, func_, data_); }
  H5Quiet(const H5Quiet&) = delete;
  H5Quiet& operator=(const H5Quiet&) = delete;

 private:
  H5E_auto2_t func_ = nullptr;
  void* data_ = nullptr;
};

// An HDF5 identifier closed by its own close function.
class H5Id {
 public:
  H5Id() = default;
  H5Id(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  H5Id(H5Id&& o) noexcept : id_(std::exchange(o.id_, -1)), close_(o.close_) {}
  H5Id& operator=(H5Id&& o) noexcept {
    reset();
    id_ = std::exchange(o.id_, -1);
    close_ = o.close_;
    return *this;
  }
  ~H5Id() { reset(); }
  hid_t get() const { return id_; }
  bool ok() const { return id_ >= 0; }
  void reset() {
    if (id_ >= 0 && close_) close_(id_);
    id_ = -1;
  }

 private:
  hid_t id_ = -1;
  herr_t (*close_)(hid_t) = nullptr;
};

// Opens an HDF5 file read-only; an InputError when it is missing, truncated or not HDF5.
H5Id h5_open_read(const std::string& path);
bool h5_exists(hid_t loc, const std::string& name);
// Dimensions of a dataset.
std::vector<hsize_t> h5_dims(hid_t dataset);
// How many values a dataset's dimensions claim, checked before anything is allocated for them: a damaged header
// can claim more than size_t counts, or far more than the file holds (a 9 kB file claiming 24 GB of points).
// Stored data holds at most about 1032 values' bytes per byte (deflate's limit; contiguous data holds one per
// byte), so more than 1100 times the dataset's stored bytes (or the file's size, whichever is smaller) plus
// 1 MiB, counted as `value_bytes` each in memory, is an InputError at `where` naming the file.
size_t h5_checked_count(const std::string& path, hid_t dataset, size_t value_bytes, const std::string& where);
// A numeric dataset read as doubles (row-major); InputError at `where` ("dataset tracks") when it is not.
std::vector<double> h5_read_doubles(const std::string& path, hid_t dataset, const std::string& where);
// A string attribute or "" when absent.
std::string h5_string_attribute(hid_t obj, const std::string& name);

}  // namespace ratbody::io::detail

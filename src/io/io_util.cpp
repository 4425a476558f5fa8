#include "io/io_util.hpp"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <limits>

namespace ratbody::io::detail {

std::vector<std::string> read_lines(const std::string& path) {
  if (std::filesystem::is_directory(path)) fail(path, "", "is a directory, expected a file");
  std::ifstream f(path, std::ios::binary);
  if (!f) fail(path, "", "cannot open for reading");
  const std::string text((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  if (text.find('\0') != std::string::npos) fail(path, "", "contains NUL bytes: not a text (CSV) file");
  std::vector<std::string> lines;
  // Every line ends with a line break: a file that stops inside a line was cut short.
  if (!text.empty() && text.back() != '\n') {
    const size_t n = static_cast<size_t>(std::count(text.begin(), text.end(), '\n')) + 1;
    fail(path, where_csv(n, 0), "the file ends inside this line, without a line break (truncated?)");
  }
  size_t begin = 0;
  while (begin < text.size()) {
    size_t end = text.find('\n', begin);
    if (end == std::string::npos) end = text.size();
    std::string line = text.substr(begin, end - begin);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    lines.push_back(std::move(line));
    begin = end + 1;
  }
  return lines;
}

LineReader::LineReader(const std::string& path) {
  if (std::filesystem::is_directory(path)) fail(path, "", "is a directory, expected a file");
  in_.open(path, std::ios::binary);
  if (!in_) fail(path, "", "cannot open for reading");
  // read_lines' checks, over the whole file, before any line is given.
  std::vector<char> block(1 << 20);
  size_t breaks = 0;
  char lastc = '\n';
  bool any = false;
  while (in_) {
    in_.read(block.data(), static_cast<std::streamsize>(block.size()));
    const size_t n = static_cast<size_t>(in_.gcount());
    if (n == 0) break;
    if (std::find(block.begin(), block.begin() + static_cast<std::ptrdiff_t>(n), '\0') != block.begin() + static_cast<std::ptrdiff_t>(n))
      fail(path, "", "contains NUL bytes: not a text (CSV) file");
    breaks += static_cast<size_t>(std::count(block.begin(), block.begin() + static_cast<std::ptrdiff_t>(n), '\n'));
    lastc = block[n - 1], any = true;
  }
  if (any && lastc != '\n') fail(path, where_csv(breaks + 1, 0), "the file ends inside this line, without a line break (truncated?)");
  in_.clear();
  in_.seekg(0);
}

bool LineReader::next(std::string& line) {
  if (again_ && have_last_) {
    again_ = false, line = last_, ++number_;
    return true;
  }
  again_ = false;
  if (!std::getline(in_, last_)) return have_last_ = false;
  if (!last_.empty() && last_.back() == '\r') last_.pop_back();
  have_last_ = true, line = last_, ++number_;
  return true;
}

std::vector<std::string> split_commas(const std::string& line) {
  std::vector<std::string> out;
  size_t begin = 0;
  while (true) {
    const size_t end = line.find(',', begin);
    if (end == std::string::npos) {
      out.push_back(line.substr(begin));
      return out;
    }
    out.push_back(line.substr(begin, end - begin));
    begin = end + 1;
  }
}

std::string where_csv(size_t line, size_t column, const std::string& header) {
  std::string s = "line " + std::to_string(line);
  if (column > 0) s += ", column " + std::to_string(column);
  if (!header.empty()) s += " (" + header + ")";
  return s;
}

H5Id h5_open_read(const std::string& path) {
  if (!std::filesystem::exists(path)) fail(path, "", "no such file");
  if (std::filesystem::is_directory(path)) fail(path, "", "is a directory, expected an HDF5 file");
  H5Quiet quiet;
  if (H5Fis_hdf5(path.c_str()) <= 0) fail(path, "", "not an HDF5 file (no HDF5 signature: garbled or not HDF5)");
  H5Id f(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (!f.ok()) fail(path, "", "cannot open as HDF5 (truncated or damaged file)");
  return f;
}

bool h5_exists(hid_t loc, const std::string& name) {
  H5Quiet quiet;
  return H5Lexists(loc, name.c_str(), H5P_DEFAULT) > 0 && H5Oexists_by_name(loc, name.c_str(), H5P_DEFAULT) > 0;
}

std::vector<hsize_t> h5_dims(hid_t dataset) {
  H5Id space(H5Dget_space(dataset), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(space.get());
  std::vector<hsize_t> dims(rank > 0 ? rank : 0);
  if (rank > 0) H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr);
  return dims;
}

size_t h5_checked_count(const std::string& path, hid_t dataset, size_t value_bytes, const std::string& where) {
  size_t n = 1;
  for (hsize_t d : h5_dims(dataset)) {
    if (d != 0 && n > std::numeric_limits<size_t>::max() / d)
      fail(path, where, "its dimensions claim more values than can be counted (damaged file)");
    n *= d;
  }
  if (n == 0) return 0;
  hsize_t file_bytes = 0;
  {
    H5Id file(H5Iget_file_id(dataset), H5Fclose);
    if (!file.ok() || H5Fget_filesize(file.get(), &file_bytes) < 0) fail(path, where, "cannot tell the file's size");
  }
  const double stored = double(std::min<hsize_t>(H5Dget_storage_size(dataset), file_bytes));
  if (double(n) * double(value_bytes) > 1100.0 * stored + double(1 << 20))
    fail(path, where, "its dimensions claim " + std::to_string(n) + " values, more than the file's " +
                          std::to_string(file_bytes) + " bytes hold (truncated or damaged file)");
  return n;
}

std::vector<double> h5_read_doubles(const std::string& path, hid_t dataset, const std::string& where) {
  H5Quiet quiet;
  H5Id type(H5Dget_type(dataset), H5Tclose);
  const H5T_class_t cls = H5Tget_class(type.get());
  if (cls != H5T_FLOAT && cls != H5T_INTEGER) fail(path, where, "expected a numeric dataset");
  const size_t n = h5_checked_count(path, dataset, sizeof(double), where);
  std::vector<double> v(n);
  if (n > 0 && H5Dread(dataset, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) < 0)
    fail(path, where, "cannot read its values (truncated or damaged file)");
  return v;
}

std::string h5_string_attribute(hid_t obj, const std::string& name) {
  H5Quiet quiet;
  if (H5Aexists(obj, name.c_str()) <= 0) return "";
  H5Id attr(H5Aopen(obj, name.c_str(), H5P_DEFAULT), H5Aclose);
  H5Id type(H5Aget_type(attr.get()), H5Tclose);
  if (H5Tget_class(type.get()) != H5T_STRING) return "";
  if (H5Tis_variable_str(type.get()) > 0) {
    char* s = nullptr;
    H5Id mem(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(mem.get(), H5T_VARIABLE);
    if (H5Aread(attr.get(), mem.get(), &s) < 0 || !s) return "";
    std::string out(s);
    H5free_memory(s);
    return out;
  }
  const size_t size = H5Tget_size(type.get());
  std::string out(size, '\0');
  if (H5Aread(attr.get(), type.get(), out.data()) < 0) return "";
  out.resize(out.find('\0') == std::string::npos ? out.size() : out.find('\0'));
  return out;
}

}  // namespace ratbody::io::detail

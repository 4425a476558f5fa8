#include "ratbody/io/safetensors.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>

#include "ratbody/error.hpp"
#include "ratbody/atomic_file.hpp"

namespace ratbody::io {
namespace {

constexpr uint64_t kMaxHeader = 100'000'000;  // the format's own limit on the JSON header

[[noreturn]] void fail(const std::string& path, const std::string& what) { throw InputError(path + ": " + what); }

uint64_t element_count(const std::vector<uint64_t>& shape) {
  uint64_t n = 1;
  for (uint64_t s : shape) {
    if (s != 0 && n > std::numeric_limits<uint64_t>::max() / s) return std::numeric_limits<uint64_t>::max();
    n *= s;
  }
  return n;
}

}  // namespace

void write_safetensors(const std::string& path, const SafetensorsFile& file) {
  nlohmann::ordered_json header = nlohmann::ordered_json::object();
  if (!file.metadata.empty()) header["__metadata__"] = file.metadata;
  uint64_t offset = 0;
  for (const auto& [name, t] : file.tensors) {
    if (name == "__metadata__") fail(path, "a tensor may not be named __metadata__");
    if (element_count(t.shape) != t.data.size())
      fail(path, "tensor '" + name + "': shape holds " + std::to_string(element_count(t.shape)) + " values, data " +
                     std::to_string(t.data.size()));
    const uint64_t bytes = t.data.size() * sizeof(float);
    header[name] = {{"dtype", "F32"}, {"shape", t.shape}, {"data_offsets", {offset, offset + bytes}}};
    offset += bytes;
  }
  std::string json = header.dump();
  json.append((8 - json.size() % 8) % 8, ' ');  // pad so that the data starts 8-byte aligned

  write_file_atomically(path, [&](std::ostream& out) {
    uint64_t n = json.size();
    unsigned char len[8];
    for (int i = 0; i < 8; ++i) len[i] = static_cast<unsigned char>(n >> (8 * i));  // little-endian
    out.write(reinterpret_cast<const char*>(len), 8);
    out.write(json.data(), static_cast<std::streamsize>(json.size()));
    for (const auto& [name, t] : file.tensors)  // float32 little-endian: the host order on every target we build for
      out.write(reinterpret_cast<const char*>(t.data.data()), static_cast<std::streamsize>(t.data.size() * sizeof(float)));
  });
}

SafetensorsFile read_safetensors(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path, "cannot open for reading");
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return parse_safetensors(bytes, path);
}

SafetensorsFile parse_safetensors(std::string_view bytes, const std::string& path) {
  if (bytes.size() < 8) fail(path, "truncated: " + std::to_string(bytes.size()) + " bytes, no header length");
  uint64_t n = 0;
  for (int i = 7; i >= 0; --i) n = (n << 8) | static_cast<unsigned char>(bytes[i]);
  if (n > kMaxHeader) fail(path, "header length " + std::to_string(n) + " exceeds the format's limit");
  if (8 + n > bytes.size())
    fail(path, "truncated: header of " + std::to_string(n) + " bytes, file of " + std::to_string(bytes.size()));
  nlohmann::json header;
  try {
    header = nlohmann::json::parse(bytes.begin() + 8, bytes.begin() + 8 + static_cast<std::ptrdiff_t>(n));
  } catch (const nlohmann::json::exception& e) {  // parse_error, and out_of_range for a number past double's range
    fail(path, std::string("header is not valid JSON: ") + e.what());
  }
  if (!header.is_object()) fail(path, "header is not a JSON object");
  const uint64_t data_size = bytes.size() - 8 - n;
  const char* data = bytes.data() + 8 + n;

  SafetensorsFile file;
  std::vector<std::pair<uint64_t, uint64_t>> ranges;
  for (const auto& [name, entry] : header.items()) {
    if (name == "__metadata__") {
      if (!entry.is_object()) fail(path, "__metadata__ is not an object");
      for (const auto& [k, v] : entry.items()) {
        if (!v.is_string()) fail(path, "__metadata__." + k + " is not a string");
        file.metadata[k] = v.get<std::string>();
      }
      continue;
    }
    const std::string where = "tensor '" + name + "'";
    if (!entry.is_object()) fail(path, where + " is not an object");
    for (const char* key : {"dtype", "shape", "data_offsets"})
      if (!entry.contains(key)) fail(path, where + ": missing field '" + key + "'");
    if (!entry["dtype"].is_string()) fail(path, where + ": dtype is not a string");
    const std::string dtype = entry["dtype"];
    if (dtype != "F32") fail(path, where + ": dtype " + dtype + " is not supported (ratbody reads F32)");
    NamedTensor t;
    if (!entry["shape"].is_array()) fail(path, where + ": shape is not an array");
    for (const auto& s : entry["shape"]) {
      if (!s.is_number_unsigned()) fail(path, where + ": shape holds a value that is not a non-negative integer");
      t.shape.push_back(s.get<uint64_t>());
    }
    const auto& off = entry["data_offsets"];
    if (!off.is_array() || off.size() != 2 || !off[0].is_number_unsigned() || !off[1].is_number_unsigned())
      fail(path, where + ": data_offsets must be [begin, end]");
    const uint64_t b = off[0], e = off[1];
    if (b > e || e > data_size)
      fail(path, where + ": data_offsets [" + std::to_string(b) + ", " + std::to_string(e) + "] outside the " +
                     std::to_string(data_size) + " data bytes");
    const uint64_t count = element_count(t.shape);
    if (count > (e - b) / sizeof(float) || (e - b) != count * sizeof(float))
      fail(path, where + ": shape holds " + std::to_string(count) + " float32 values but data_offsets span " +
                     std::to_string(e - b) + " bytes");
    t.data.resize(count);
    std::memcpy(t.data.data(), data + b, e - b);
    ranges.push_back({b, e});
    file.tensors.emplace(name, std::move(t));
  }
  std::sort(ranges.begin(), ranges.end());
  for (size_t i = 1; i < ranges.size(); ++i)
    if (ranges[i].first < ranges[i - 1].second) fail(path, "tensors' data_offsets overlap");
  return file;
}

}  // namespace ratbody::io

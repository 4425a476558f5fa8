// safetensors files (https://huggingface.co/docs/safetensors): an 8-byte little-endian header length, a
// JSON header {"NAME": {"dtype": "F32", "shape": [...], "data_offsets": [begin, end]}, ...,
// "__metadata__": {"key": "string", ...}}, then the tensors' bytes. ratbody writes and reads float32
// tensors; the reader is strict and names the file and the field that is wrong.
#pragma once
#include <cstdint>
#include <map>
#include <string>
#include <string_view>
#include <vector>

namespace ratbody::io {

struct NamedTensor {
  std::vector<uint64_t> shape;
  std::vector<float> data;  // row-major, product(shape) values
};

struct SafetensorsFile {
  std::map<std::string, NamedTensor> tensors;
  std::map<std::string, std::string> metadata;
};

// Writes to a temporary name beside `path`, then renames: a reader never sees half a file.
// Throws InputError if a tensor's data does not match its shape, or the file cannot be written.
void write_safetensors(const std::string& path, const SafetensorsFile& file);

// Throws InputError naming the file and what is wrong (truncated, bad header, unsupported dtype,
// overlapping or out-of-range offsets, shape and size disagreeing, ...).
SafetensorsFile read_safetensors(const std::string& path);

// The same from a file's bytes already in memory (an embedded asset); `name` stands for the path in messages.
SafetensorsFile parse_safetensors(std::string_view bytes, const std::string& name);

}  // namespace ratbody::io

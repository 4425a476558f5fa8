// safetensors checkpoints: round trip, the byte layout of the format, and a clear error (naming the file and
// the field) for every kind of bad file, with nothing half-written.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "ratbody/check.hpp"
#include "ratbody/error.hpp"
#include "ratbody/io/safetensors.hpp"
#include "ratbody/atomic_file.hpp"
#include "support/files.hpp"

using namespace ratbody;
using namespace ratbody::io;
namespace fs = std::filesystem;

namespace {

// In the test binary's scratch folder, which is removed when the binary ends.
fs::path scratch(const std::string& name) { return test::temp_path(name); }

SafetensorsFile sample() {
  SafetensorsFile f;
  f.tensors["encoder.0.attn.q.weight"] = {{4, 3}, random_vector(12, 1)};
  f.tensors["head.bias"] = {{3}, random_vector(3, 2)};
  f.tensors["scalar"] = {{}, {2.5f}};
  f.metadata["config"] = R"({"d": 128})";
  f.metadata["keypoints"] = "nose,eye_left";
  return f;
}

void write_bytes(const fs::path& p, const std::string& header, const std::string& data) {
  std::ofstream out(p, std::ios::binary);
  uint64_t n = header.size();
  for (int i = 0; i < 8; ++i) out.put(static_cast<char>(n >> (8 * i)));
  out << header << data;
}

void expect_error(const fs::path& p, const std::string& fragment) {
  try {
    read_safetensors(p.string());
    FAIL() << "expected an error for " << p;
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(p.string()), std::string::npos) << msg;  // names the file
    EXPECT_NE(msg.find(fragment), std::string::npos) << msg;
  }
}

}  // namespace

TEST(io_safetensors, round_trip_keeps_tensors_and_metadata) {
  auto p = scratch("round.safetensors");
  write_safetensors(p.string(), sample());
  auto back = read_safetensors(p.string());
  auto want = sample();
  ASSERT_EQ(back.tensors.size(), want.tensors.size());
  for (auto& [name, t] : want.tensors) {
    ASSERT_TRUE(back.tensors.count(name)) << name;
    EXPECT_EQ(back.tensors[name].shape, t.shape);
    EXPECT_EQ(back.tensors[name].data, t.data);
  }
  EXPECT_EQ(back.metadata, want.metadata);
  EXPECT_FALSE(fs::exists(ratbody::temporary_path(p.string())));
}

// The bytes of a file in memory (an embedded model) parse to what the file reads to; bad bytes name the given name.
TEST(io_safetensors, bytes_in_memory_parse_as_the_file_does) {
  auto p = scratch("in_memory.safetensors");
  write_safetensors(p.string(), sample());
  std::ifstream in(p, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto a = read_safetensors(p.string()), b = parse_safetensors(bytes, "embedded model");
  ASSERT_EQ(a.tensors.size(), b.tensors.size());
  for (const auto& [name, t] : a.tensors) {
    ASSERT_TRUE(b.tensors.count(name)) << name;
    EXPECT_EQ(b.tensors.at(name).shape, t.shape);
    EXPECT_EQ(b.tensors.at(name).data, t.data);
  }
  EXPECT_EQ(a.metadata, b.metadata);
  try {
    parse_safetensors(std::string_view(bytes).substr(0, bytes.size() - 3), "embedded model");
    ADD_FAILURE() << "truncated bytes were accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("embedded model: ", 0), 0u) << e.what();
  }
}

TEST(io_safetensors, layout_is_the_standard_one) {
  // 8-byte little-endian length, JSON padded to 8 bytes, then the data: what other readers expect.
  auto p = scratch("layout.safetensors");
  write_safetensors(p.string(), sample());
  std::ifstream in(p, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  uint64_t n = 0;
  for (int i = 7; i >= 0; --i) n = (n << 8) | static_cast<unsigned char>(bytes[i]);
  EXPECT_EQ(n % 8, 0u);
  const std::string header = bytes.substr(8, n);
  EXPECT_EQ(header.front(), '{');
  EXPECT_NE(header.find(R"("dtype":"F32")"), std::string::npos);
  EXPECT_NE(header.find(R"("__metadata__")"), std::string::npos);
  EXPECT_EQ(bytes.size(), 8 + n + (12 + 3 + 1) * 4);
}

TEST(io_safetensors, bad_files_get_clear_errors) {
  auto p = scratch("bad.safetensors");
  { std::ofstream(p, std::ios::binary) << "abc"; }
  expect_error(p, "truncated");
  write_bytes(p, "{\"a\":", "");
  expect_error(p, "not valid JSON");
  write_bytes(p, R"({"w":{"dtype":"F16","shape":[2],"data_offsets":[0,4]}})", std::string(4, '\0'));
  expect_error(p, "dtype F16 is not supported");
  write_bytes(p, R"({"w":{"dtype":"F32","shape":[3],"data_offsets":[0,8]}})", std::string(8, '\0'));
  expect_error(p, "tensor 'w': shape holds 3 float32 values but data_offsets span 8 bytes");
  write_bytes(p, R"({"w":{"dtype":"F32","shape":[4],"data_offsets":[0,16]}})", std::string(8, '\0'));
  expect_error(p, "outside the 8 data bytes");
  write_bytes(p, R"({"a":{"dtype":"F32","shape":[2],"data_offsets":[0,8]},"b":{"dtype":"F32","shape":[2],"data_offsets":[4,12]}})",
              std::string(12, '\0'));
  expect_error(p, "overlap");
  write_bytes(p, R"({"w":{"dtype":"F32","shape":[1]}})", "");
  expect_error(p, "missing field 'data_offsets'");
  write_bytes(p, R"({"__metadata__":{"k":3}})", "");
  expect_error(p, "__metadata__.k is not a string");
  // A full file cut short.
  write_safetensors(p.string(), sample());
  fs::resize_file(p, fs::file_size(p) - 10);
  expect_error(p, "outside the");
}

TEST(io_safetensors, writer_rejects_inconsistent_tensors_and_leaves_nothing) {
  auto p = scratch("never.safetensors");
  SafetensorsFile f;
  f.tensors["w"] = {{2, 2}, {1, 2, 3}};
  EXPECT_THROW(write_safetensors(p.string(), f), InputError);
  EXPECT_FALSE(fs::exists(p));
  EXPECT_FALSE(fs::exists(ratbody::temporary_path(p.string())));
}

// Test support: scratch files and the message of an expected InputError.
#pragma once
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "ratbody/error.hpp"

namespace ratbody::test {

// This test process's own scratch folder (one per process, so parallel ctest runs never meet), removed when
// the process ends unless RATBODY_KEEP_TEST_FILES is set (to look at what a failing test wrote).
struct ScratchDir {
  std::filesystem::path dir = std::filesystem::temp_directory_path() / ("ratbody_test_" + std::to_string(::getpid()));
  ~ScratchDir() {
    std::error_code ec;
    if (!std::getenv("RATBODY_KEEP_TEST_FILES")) std::filesystem::remove_all(dir, ec);
  }
};

// A path in the scratch folder.
inline std::string temp_path(const std::string& name) {
  static const ScratchDir scratch;
  std::filesystem::create_directories(scratch.dir);
  return (scratch.dir / name).string();
}

// Writes `text` to temp_path(name) and returns the path.
inline std::string write_text(const std::string& name, const std::string& text) {
  const std::string p = temp_path(name);
  std::ofstream(p, std::ios::binary) << text;
  return p;
}

// The whole file as bytes ("" when it cannot be read).
inline std::string read_file(const std::filesystem::path& path) {
  std::ifstream f(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}

// The message of the InputError that f throws (fails the test when none is thrown).
template <class Fn>
std::string error_of(Fn f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no InputError thrown";
  return "";
}

}  // namespace ratbody::test

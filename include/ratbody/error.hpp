// Errors that cross the library boundary. Nothing in ratbody aborts: every failure is one of these.
#pragma once
#include <stdexcept>
#include <string>

namespace ratbody {

// Bad input from a user: a file, a line, a field or an argument that is not what was expected.
// The message names where and what (the CLI exits with code 2 on these).
struct InputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// A failure of the GPU runtime: no device, out of memory, device lost, a Vulkan call that failed.
struct GpuError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

}  // namespace ratbody

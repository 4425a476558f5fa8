#pragma once
#include <cstdint>
#include <string>

namespace ratbody::cli {
// Prints the device table of `ratbody devices` (shared with `ratbody demo`).
void print_devices(const std::string& request);
// Runs the kernel self-check and prints its table; returns the number of failing rows.
int print_selfcheck(const std::string& device, uint64_t seed);
}  // namespace ratbody::cli

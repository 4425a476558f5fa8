// The backends' tuning knobs read from the environment (docs/kernels.md, "Environment knobs"). Each is validated
// where it is read: a value the knob does not take is an InputError naming the variable, the value and what it
// takes, never a silent fallback or a division by zero.
#pragma once
#include <cstdint>
#include <initializer_list>
#include <optional>

namespace ratbody::detail {

// Unset or empty: nullopt. Otherwise one of `allowed` (a decimal integer), or InputError.
std::optional<uint32_t> env_choice(const char* name, std::initializer_list<uint32_t> allowed);

// Unset or empty: false. "1": true, "0": false; anything else is an InputError.
bool env_switch(const char* name);

}  // namespace ratbody::detail

#include "backend/env_knobs.hpp"

#include <cstdlib>
#include <string>

#include "ratbody/error.hpp"

namespace ratbody::detail {

std::optional<uint32_t> env_choice(const char* name, std::initializer_list<uint32_t> allowed) {
  const char* v = std::getenv(name);
  if (!v || !*v) return std::nullopt;
  std::string list;
  for (const uint32_t a : allowed) list += (list.empty() ? "" : ", ") + std::to_string(a);
  const std::string text(v);
  const bool digits = text.size() <= 9 && text.find_first_not_of("0123456789") == std::string::npos;
  if (digits)
    for (const uint32_t a : allowed)
      if (std::stoul(text) == a) return a;
  throw InputError(std::string(name) + " must be one of " + list + " (unset for the measured default), got '" + text + "'");
}

bool env_switch(const char* name) {
  const char* v = std::getenv(name);
  if (!v || !*v) return false;
  const std::string text(v);
  if (text == "1") return true;
  if (text == "0") return false;
  throw InputError(std::string(name) + " must be 1 or 0 (or unset), got '" + text + "'");
}

}  // namespace ratbody::detail

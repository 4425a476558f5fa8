// `ratbody --version` and the version written into predict's outputs (src/cli/version.hpp).
#include "cli/version.hpp"

#include "ratbody_version.hpp"  // generated: RATBODY_VERSION, RATBODY_COMMIT

namespace ratbody::cli {

std::string version() { return RATBODY_VERSION; }
std::string commit() { return RATBODY_COMMIT; }
std::string version_line() {
  const std::string c = commit();
  return "ratbody " + version() + (c.empty() ? "" : " (commit " + c + ")");
}

}  // namespace ratbody::cli

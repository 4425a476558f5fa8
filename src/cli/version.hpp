// Which ratbody this is: PROJECT_VERSION and, when built from a git checkout, the commit (cmake/Version.cmake).
#pragma once
#include <string>

namespace ratbody::cli {

std::string version();         // "0.1.0"
std::string commit();          // "54bc845a1b2c" or "54bc845a1b2c-dirty"; "" outside a git checkout
std::string version_line();    // "ratbody 0.1.0 (commit 54bc845a1b2c)" or "ratbody 0.1.0"

}  // namespace ratbody::cli

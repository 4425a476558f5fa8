#include "sim/assets.hpp"

#include <cstddef>

namespace ratbody::sim {
namespace embedded {
extern const std::uint8_t rodent_xml[];
extern const std::size_t rodent_xml_size;
extern const std::uint8_t rodent_skin[];
extern const std::size_t rodent_skin_size;
}  // namespace embedded

std::string_view rodent_xml() {
  return {reinterpret_cast<const char*>(embedded::rodent_xml), embedded::rodent_xml_size};
}
std::span<const std::uint8_t> rodent_skin() { return {embedded::rodent_skin, embedded::rodent_skin_size}; }

}  // namespace ratbody::sim

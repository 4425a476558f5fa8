// The dm_control rodent, embedded into the library at build time (src/sim/EmbedAsset.cmake).
#pragma once
#include <cstdint>
#include <span>
#include <string_view>

namespace ratbody::sim {

std::string_view rodent_xml();                 // assets/dm_control_rodent/rodent.xml
std::span<const std::uint8_t> rodent_skin();   // assets/dm_control_rodent/rodent_walker_skin.skn

}  // namespace ratbody::sim

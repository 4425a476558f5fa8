# src/sim: the simulated RatDome (rodent model, individuals, behaviour, dome cameras, rendering); it writes data/.
file(GLOB RATBODY_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
target_sources(ratbody PRIVATE ${RATBODY_SIM_SOURCES})

# The dm_control rodent is embedded into the library: assets/dm_control_rodent/* -> C++ byte arrays.
include(${CMAKE_SOURCE_DIR}/cmake/EmbedAssets.cmake)
ratbody_embed_assets(ratbody_sim_assets ratbody::sim::embedded ${CMAKE_SOURCE_DIR}/assets/dm_control_rodent
  "rodent.xml:rodent_xml" "rodent_walker_skin.skn:rodent_skin")

find_package(PkgConfig REQUIRED)
pkg_check_modules(RATBODY_TINYXML2 REQUIRED IMPORTED_TARGET tinyxml2)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
# nlohmann/json.hpp lives in /usr/include: no target to link (its imported target would mark /usr/include as a
# system directory for the whole library, which breaks sources that add /usr/include themselves).
find_file(RATBODY_NLOHMANN_JSON nlohmann/json.hpp REQUIRED)
target_link_libraries(ratbody PRIVATE PkgConfig::RATBODY_TINYXML2 ${OpenCV_LIBS})

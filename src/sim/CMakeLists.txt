# src/sim: the simulated RatDome (rodent model, individuals, behaviour, dome cameras, rendering); it writes data/.
file(GLOB RATBODY_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
target_sources(ratbody PRIVATE ${RATBODY_SIM_SOURCES})

# The dm_control rodent is embedded into the library: assets/dm_control_rodent/* -> C++ byte arrays.
set(_assets ${CMAKE_SOURCE_DIR}/assets/dm_control_rodent)
foreach(pair "rodent.xml:rodent_xml" "rodent_walker_skin.skn:rodent_skin")
  string(REPLACE ":" ";" pair ${pair})
  list(GET pair 0 file)
  list(GET pair 1 ident)
  set(out ${CMAKE_CURRENT_BINARY_DIR}/embedded_${ident}.cpp)
  add_custom_command(OUTPUT ${out}
    COMMAND ${CMAKE_COMMAND} -DIN=${_assets}/${file} -DOUT=${out} -DNAME=${ident} -DNAMESPACE=ratbody::sim::embedded
            -P ${CMAKE_SOURCE_DIR}/cmake/EmbedAsset.cmake
    DEPENDS ${_assets}/${file} ${CMAKE_SOURCE_DIR}/cmake/EmbedAsset.cmake
    COMMENT "Embedding ${file}" VERBATIM)
  target_sources(ratbody PRIVATE ${out})
  list(APPEND _embedded ${out})
endforeach()
# The rule for a generated file lives in this directory; the library target is in the top directory,
# so a custom target here builds the files first.
add_custom_target(ratbody_sim_assets DEPENDS ${_embedded})
add_dependencies(ratbody ratbody_sim_assets)

find_package(PkgConfig REQUIRED)
pkg_check_modules(RATBODY_TINYXML2 REQUIRED IMPORTED_TARGET tinyxml2)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
# nlohmann/json.hpp lives in /usr/include: no target to link (its imported target would mark /usr/include as a
# system directory for the whole library, which breaks sources that add /usr/include themselves).
find_file(RATBODY_NLOHMANN_JSON nlohmann/json.hpp REQUIRED)
target_link_libraries(ratbody PRIVATE PkgConfig::RATBODY_TINYXML2 ${OpenCV_LIBS})

# src/io: file formats (safetensors checkpoints, keypoint readers, surface writers). nlohmann/json is
# header-only in /usr/include. HDF5 (sleap-anipose, DeepLabCut, surface .h5) and matio (DANNCE .mat) are
# PRIVATE: no public header includes them, so the installed package needs neither.
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
target_sources(ratbody PRIVATE ${sources})
find_file(RATBODY_IO_NLOHMANN_JSON nlohmann/json.hpp REQUIRED)

find_package(HDF5 REQUIRED COMPONENTS C)
find_package(PkgConfig REQUIRED)
pkg_check_modules(RATBODY_MATIO REQUIRED matio)
# Include directories only for this folder's sources (the HDF5 headers are not on the default path).
set_source_files_properties(${sources} TARGET_DIRECTORY ratbody PROPERTIES
  INCLUDE_DIRECTORIES "${HDF5_INCLUDE_DIRS};${RATBODY_MATIO_INCLUDE_DIRS}")
target_link_libraries(ratbody PRIVATE ${HDF5_C_LIBRARIES} ${RATBODY_MATIO_LINK_LIBRARIES})
target_compile_definitions(ratbody PRIVATE ${HDF5_DEFINITIONS})

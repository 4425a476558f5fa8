# src/io: file formats (safetensors checkpoints). nlohmann/json is header-only in /usr/include.
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
target_sources(ratbody PRIVATE ${sources})
find_file(RATBODY_IO_NLOHMANN_JSON nlohmann/json.hpp REQUIRED)

# src/data: what a lab brings and keeps: the dataset folder (tables, splits, masks and images paths) and the
# multi-camera calibration. The simulator writes these; the model, capture and the CLI read them.
file(GLOB RATBODY_DATA_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
target_sources(ratbody PRIVATE ${RATBODY_DATA_SOURCES})
# nlohmann/json.hpp (dataset.json, splits.json) is header-only in /usr/include.
find_file(RATBODY_NLOHMANN_JSON nlohmann/json.hpp REQUIRED)

# src/eval: evaluation reports (statistics, report.json / report.md, the error histogram PNG). nlohmann/json is
# header-only in /usr/include; OpenCV draws and encodes the histogram and stays PRIVATE (no public header
# includes it).
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
target_sources(ratbody PRIVATE ${sources})
find_file(RATBODY_EVAL_NLOHMANN_JSON nlohmann/json.hpp REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
target_link_libraries(ratbody PRIVATE opencv_core opencv_imgproc opencv_imgcodecs)

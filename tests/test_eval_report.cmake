# The report tests decode the histogram PNG (OpenCV) and parse report.json (nlohmann/json, header-only).
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs)
target_link_libraries(${name} PRIVATE opencv_core opencv_imgcodecs)

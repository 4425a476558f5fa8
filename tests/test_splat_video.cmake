# The test reads the MP4 back with OpenCV's videoio.
find_package(OpenCV REQUIRED COMPONENTS core videoio)
target_link_libraries(${name} PRIVATE opencv_core opencv_videoio)

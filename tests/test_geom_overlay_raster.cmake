# OpenCV's projectPoints is the oracle of the projection.
find_package(OpenCV REQUIRED COMPONENTS core calib3d)
target_link_libraries(${name} PRIVATE opencv_core opencv_calib3d)

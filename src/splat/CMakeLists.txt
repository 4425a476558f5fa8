# src/splat: GaussianRat (binding, rasteriser, training, rendering).
file(GLOB RATBODY_SPLAT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
target_sources(ratbody PRIVATE ${RATBODY_SPLAT_SOURCES})
# The binding's host side uses Eigen; cameras undistort with OpenCV's calib3d and read/write images with imgcodecs
# (src/splat/camera.cpp), and write MP4 with videoio (src/splat/video.cpp). PRIVATE: no public splat header includes
# OpenCV.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs calib3d videoio)
target_link_libraries(ratbody PRIVATE Eigen3::Eigen opencv_core opencv_imgproc opencv_imgcodecs opencv_calib3d opencv_videoio)

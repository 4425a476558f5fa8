# src/splat: GaussianRat — the binding of 3D Gaussians to the dense surface, the rasteriser, training, rendering.
file(GLOB RATBODY_SPLAT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
target_sources(ratbody PRIVATE ${RATBODY_SPLAT_SOURCES})
# Eigen (the binding's host side) and OpenCV (undistortion: calib3d; images: imgcodecs) stay PRIVATE.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs calib3d)
target_link_libraries(ratbody PRIVATE Eigen3::Eigen opencv_core opencv_imgproc opencv_imgcodecs opencv_calib3d)

# src/model: RatBodyFormer around the network — the canonical surface and its points, normalisation,
# positional features, losses, per-rat parameters, training, inference, checkpoints.
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
target_sources(ratbody PRIVATE ${sources})
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
target_link_libraries(ratbody PRIVATE opencv_core opencv_imgproc opencv_imgcodecs)

# src/model: RatBodyFormer around the network — the canonical surface and its points, normalisation,
# positional features, losses, per-rat parameters, training, inference, checkpoints.
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
target_sources(ratbody PRIVATE ${sources})
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
target_link_libraries(ratbody PRIVATE opencv_core opencv_imgproc opencv_imgcodecs)

# The template rat (assets/template/, made by `ratbody simulate --template`) is embedded into the library: the
# model reads it instead of running the simulator (model/template_canonical).
set(_template ${CMAKE_SOURCE_DIR}/assets/template)
set(_embedded_template "")
foreach(pair "rat_reference_pose.ply:template_ply" "rat_reference_keypoints.csv:template_keypoints")
  string(REPLACE ":" ";" pair ${pair})
  list(GET pair 0 file)
  list(GET pair 1 ident)
  set(out ${CMAKE_CURRENT_BINARY_DIR}/embedded_${ident}.cpp)
  add_custom_command(OUTPUT ${out}
    COMMAND ${CMAKE_COMMAND} -DIN=${_template}/${file} -DOUT=${out} -DNAME=${ident} -DNAMESPACE=ratbody::model::embedded
            -P ${CMAKE_SOURCE_DIR}/cmake/EmbedAsset.cmake
    DEPENDS ${_template}/${file} ${CMAKE_SOURCE_DIR}/cmake/EmbedAsset.cmake
    COMMENT "Embedding ${file}" VERBATIM)
  target_sources(ratbody PRIVATE ${out})
  list(APPEND _embedded_template ${out})
endforeach()
add_custom_target(ratbody_model_assets DEPENDS ${_embedded_template})
add_dependencies(ratbody ratbody_model_assets)

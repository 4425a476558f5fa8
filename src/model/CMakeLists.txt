# src/model: RatBodyFormer around the network — the canonical surface and its points, normalisation,
# positional features, losses, per-rat parameters, training, inference, checkpoints.
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
target_sources(ratbody PRIVATE ${sources})
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
target_link_libraries(ratbody PRIVATE opencv_core opencv_imgproc opencv_imgcodecs)

# The template rat (assets/template/, made by `ratbody simulate --template`) is embedded into the library: the
# model reads it instead of running the simulator (model/template_canonical).
include(${CMAKE_SOURCE_DIR}/cmake/EmbedAssets.cmake)
ratbody_embed_assets(ratbody_model_assets ratbody::model::embedded ${CMAKE_SOURCE_DIR}/assets/template
  "rat_reference_pose.ply:template_ply" "rat_reference_keypoints.csv:template_keypoints")

# The shipped pretrained model (assets/models/, its card MODEL_CARD.md; remade by assets/models/remake.sh) is
# embedded too: `ratbody predict` without --model uses it (model/shipped_model).
ratbody_embed_assets(ratbody_model_shipped ratbody::model::embedded ${CMAKE_SOURCE_DIR}/assets/models
  "ratbody-sim-rat10.safetensors:shipped_model")

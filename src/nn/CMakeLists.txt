# src/nn: Transformer layers written once against ratbody::Backend (so they run on vk and ref).
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
target_sources(ratbody PRIVATE ${sources})

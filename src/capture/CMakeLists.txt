# src/capture: what turns a capture into training data — here the semi-automatic annotation (minimum-cost
# assignment of triangulated beads to a model's predictions).
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
target_sources(ratbody PRIVATE ${sources})

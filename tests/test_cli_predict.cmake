# Runs the built tool; the progress line and the option parsers of predict are tested on their own too.
target_compile_definitions(${name} PRIVATE RATBODY_CLI_PATH="$<TARGET_FILE:ratbody_cli>")
target_sources(${name} PRIVATE ${CMAKE_SOURCE_DIR}/src/cli/progress.cpp ${CMAKE_SOURCE_DIR}/src/cli/predict_inputs.cpp)
add_dependencies(${name} ratbody_cli)

# Reads the internal sim headers (Eigen types) to re-simulate the true marker ids, and runs the built tool.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
target_link_libraries(${name} PRIVATE Eigen3::Eigen)
target_compile_definitions(${name} PRIVATE RATBODY_CLI_PATH="$<TARGET_FILE:ratbody_cli>")
add_dependencies(${name} ratbody_cli)

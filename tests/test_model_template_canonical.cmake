# The model's and the internal sim headers expose Eigen types; the end-to-end test runs the built tool.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
target_link_libraries(${name} PRIVATE Eigen3::Eigen)
target_compile_definitions(${name} PRIVATE RATBODY_CLI_PATH="$<TARGET_FILE:ratbody_cli>")
add_dependencies(${name} ratbody_cli)

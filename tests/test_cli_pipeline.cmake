# Runs the built tool end to end and reads its outputs back with the io readers and, for the meshes, the geometry.
target_compile_definitions(${name} PRIVATE RATBODY_CLI_PATH="$<TARGET_FILE:ratbody_cli>")
add_dependencies(${name} ratbody_cli)

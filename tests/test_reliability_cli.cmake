# Runs the built tool under a file-size limit and into folders that cannot be made.
target_compile_definitions(${name} PRIVATE RATBODY_CLI_PATH="$<TARGET_FILE:ratbody_cli>")
add_dependencies(${name} ratbody_cli)

# Runs the built tool (GaussianRat's commands) and reads its outputs with the splat and io readers.
target_compile_definitions(${name} PRIVATE RATBODY_CLI_PATH="$<TARGET_FILE:ratbody_cli>")
add_dependencies(${name} ratbody_cli)

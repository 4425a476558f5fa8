# The option parser is tested on its own (src/cli/args.cpp), and through the built tool for the commands' options.
target_compile_definitions(${name} PRIVATE RATBODY_CLI_PATH="$<TARGET_FILE:ratbody_cli>")
target_sources(${name} PRIVATE ${CMAKE_SOURCE_DIR}/src/cli/args.cpp)
add_dependencies(${name} ratbody_cli)

# Runs the built tool; OpenCV's projectPoints is the test's own projection (the oracle for the keypoints drawn).
target_compile_definitions(${name} PRIVATE RATBODY_CLI_PATH="$<TARGET_FILE:ratbody_cli>")
add_dependencies(${name} ratbody_cli)
find_package(OpenCV REQUIRED COMPONENTS core calib3d)
target_link_libraries(${name} PRIVATE opencv_core opencv_calib3d)

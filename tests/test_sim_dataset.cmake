find_package(PkgConfig REQUIRED)
pkg_check_modules(RATBODY_TEST_TINYXML2 REQUIRED IMPORTED_TARGET tinyxml2)
target_link_libraries(${name} PRIVATE PkgConfig::RATBODY_TEST_TINYXML2)
# The depth test reads an OpenEXR map and a PNG mask back.
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs)
target_link_libraries(${name} PRIVATE ${OpenCV_LIBS})

find_package(PkgConfig REQUIRED)
pkg_check_modules(RATBODY_TEST_TINYXML2 REQUIRED IMPORTED_TARGET tinyxml2)
target_link_libraries(${name} PRIVATE PkgConfig::RATBODY_TEST_TINYXML2)

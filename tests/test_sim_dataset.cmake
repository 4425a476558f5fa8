# The sim tests read the internal sim headers (Eigen types) and parse the XML themselves (tinyxml2).
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(PkgConfig REQUIRED)
pkg_check_modules(RATBODY_TEST_TINYXML2 REQUIRED IMPORTED_TARGET tinyxml2)
target_link_libraries(${name} PRIVATE Eigen3::Eigen PkgConfig::RATBODY_TEST_TINYXML2)
# The depth test reads an OpenEXR map and a PNG mask back.
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs)
target_link_libraries(${name} PRIVATE ${OpenCV_LIBS})

# The keypoint tests read the fixtures independently (libmatio, libhdf5) and write MAT v5 / v7.3 and HDF5
# inputs (wrong units, several tracks, a DeepLabCut table) that no fixture provides.
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(PkgConfig REQUIRED)
pkg_check_modules(RATBODY_TEST_MATIO REQUIRED IMPORTED_TARGET matio)
target_include_directories(${name} PRIVATE ${HDF5_INCLUDE_DIRS})
target_link_libraries(${name} PRIVATE ${HDF5_C_LIBRARIES} PkgConfig::RATBODY_TEST_MATIO)

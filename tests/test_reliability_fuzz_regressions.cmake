# The fuzz targets' entries (tests/fuzz/targets.cpp), built here with the normal compiler against the library.
target_sources(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/targets.cpp)
# targets.cpp counts the HDF5 identifiers left open after each HDF5 reader (libhdf5's C API).
find_package(HDF5 REQUIRED COMPONENTS C)
target_include_directories(${name} PRIVATE ${HDF5_INCLUDE_DIRS})
target_link_libraries(${name} PRIVATE ${HDF5_C_LIBRARIES})

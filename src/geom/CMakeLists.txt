# src/geom: meshes, Laplace–Beltrami, ARAP, the canonical surface. Private dependencies: Eigen (also in the
# public headers), CHOLMOD (SuiteSparse), CGAL (closest points only, one .cpp), Spectra (headers).
file(GLOB RATBODY_GEOM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
target_sources(ratbody PRIVATE ${RATBODY_GEOM_SOURCES})

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(CGAL REQUIRED)
find_path(CHOLMOD_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse REQUIRED)
find_library(CHOLMOD_LIBRARY cholmod REQUIRED)
find_path(SPECTRA_INCLUDE_DIR Spectra/SymGEigsShiftSolver.h REQUIRED)

# kernels_ref/arap_* and polar3 use no Eigen; src/geom and the tests do.
target_include_directories(ratbody PRIVATE ${CHOLMOD_INCLUDE_DIR} ${SPECTRA_INCLUDE_DIR})
# Eigen stays PRIVATE so the installed package does not depend on an exported Eigen target; a consumer of
# include/ratbody/geom/ adds Eigen itself (the tests do, in tests/test_geom_*.cmake).
target_link_libraries(ratbody PRIVATE Eigen3::Eigen CGAL::CGAL ${CHOLMOD_LIBRARY})

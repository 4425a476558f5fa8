# src/geom: meshes, Laplace–Beltrami, ARAP, the canonical surface. Dependencies: Eigen (public, linked by the
# top CMakeLists), CHOLMOD (SuiteSparse), CGAL (closest points only, one .cpp), Spectra (headers), OpenCV
# (PNG writing in render_mesh.cpp).
file(GLOB RATBODY_GEOM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
target_sources(ratbody PRIVATE ${RATBODY_GEOM_SOURCES})

find_package(CGAL REQUIRED)
find_path(CHOLMOD_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse REQUIRED)
find_library(CHOLMOD_LIBRARY cholmod REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs)  # render_mesh.cpp: PNG output
find_path(SPECTRA_INCLUDE_DIR Spectra/SymGEigsShiftSolver.h REQUIRED)

target_include_directories(ratbody PRIVATE ${CHOLMOD_INCLUDE_DIR} ${SPECTRA_INCLUDE_DIR})
target_link_libraries(ratbody PRIVATE ${CHOLMOD_LIBRARY} opencv_core opencv_imgcodecs)

# CGAL: only src/geom/closest_point.cpp includes it. Linking CGAL::CGAL would put its -frounding-math on every
# source of the library (measured: polar3 about 1.5x slower with it), so that flag goes on that one file only.
# Debian's CGAL headers are in /usr/include (no include directory to add; adding CGAL's would put
# -isystem /usr/include first, which breaks libstdc++'s #include_next). The AABB tree over
# Simple_cartesian<double> needs neither GMP nor MPFR.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/closest_point.cpp TARGET_DIRECTORY ratbody PROPERTIES
  COMPILE_OPTIONS "-frounding-math")

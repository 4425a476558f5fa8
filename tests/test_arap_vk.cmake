# The geometry headers expose Eigen types; CGAL and CHOLMOD stay inside the library.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
target_link_libraries(${name} PRIVATE Eigen3::Eigen)

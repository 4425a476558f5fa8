# The model's headers expose Eigen types.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
target_link_libraries(${name} PRIVATE Eigen3::Eigen)

# One GoogleTest binary per tests/test_*.cpp, all sharing tests/support (the test main, which turns the
# Khronos validation layer on for every Vulkan context and fails any test that produced a message).
find_package(GTest REQUIRED)
include(GoogleTest)

add_library(ratbody_test_support STATIC support/main.cpp support/vk_fixture.cpp)
target_include_directories(ratbody_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_SOURCE_DIR}/src ${CMAKE_SOURCE_DIR})
target_link_libraries(ratbody_test_support PUBLIC ratbody GTest::gtest)
target_compile_definitions(ratbody_test_support PUBLIC
  RATBODY_SHARED_DIR="${CMAKE_SOURCE_DIR}/../shared" RATBODY_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

# Extra private dependencies of a test binary (a part's tests may need its libraries' headers).
set(RATBODY_TEST_EXTRA_LIBS "" CACHE INTERNAL "")

file(GLOB test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(src ${test_sources})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE ratbody_test_support)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${name}.cmake)
    include(${CMAKE_CURRENT_SOURCE_DIR}/${name}.cmake)  # per-test extra dependencies, if any
  endif()
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 60
    PROPERTIES ENVIRONMENT "LP_NUM_THREADS=2" TIMEOUT 600)
endforeach()

# A program in examples/ built against the *installed* package.
add_test(NAME install.example_links_installed_package
  COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${CMAKE_BINARY_DIR} -DSOURCE_DIR=${CMAKE_SOURCE_DIR}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/install_example.cmake)
set_tests_properties(install.example_links_installed_package PROPERTIES TIMEOUT 600)

# The layering of docs/architecture.md over every include line, and a made-up tree that breaks it, to show that
# the check fails (and says why) when a part uses a part above it or the library includes a kernel reference.
add_test(NAME layering.parts_use_only_lower_parts
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_SOURCE_DIR} -P ${CMAKE_SOURCE_DIR}/cmake/CheckLayering.cmake)
set(_bad ${CMAKE_CURRENT_BINARY_DIR}/layering_fixture)
file(WRITE ${_bad}/src/geom/uses_model.cpp "#include \"ratbody/model/train.hpp\"\n#include \"ratbody/backend.hpp\"\n")
file(WRITE ${_bad}/src/model/uses_reference.cpp "#include \"kernels_ref/gemm.hpp\"\n#include \"ratbody/geom/mesh.hpp\"\n")
add_test(NAME layering.check_fails_on_a_broken_tree
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${_bad} -DFIXTURE=ON -P ${CMAKE_SOURCE_DIR}/cmake/CheckLayering.cmake)
set_tests_properties(layering.check_fails_on_a_broken_tree PROPERTIES
  PASS_REGULAR_EXPRESSION "src/geom/uses_model.cpp -> ratbody/model/train.hpp: part geom uses part model.*src/model/uses_reference.cpp -> kernels_ref/gemm.hpp: the library includes a kernel reference")

# The command-line tool's tests run the built binary.
if(TARGET test_cli)
  target_compile_definitions(test_cli PRIVATE RATBODY_CLI_PATH="$<TARGET_FILE:ratbody_cli>")
  add_dependencies(test_cli ratbody_cli)
endif()

# workflows/Snakefile on the fixtures (label workflow).
add_subdirectory(workflow)

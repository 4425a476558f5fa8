cmake_minimum_required(VERSION 3.25)
project(ratbody VERSION 0.1.0 DESCRIPTION "Dense rat body surfaces from sparse 3D keypoints" LANGUAGES C CXX)

option(RATBODY_BUILD_TESTS "Build the GoogleTest suite" ON)
option(RATBODY_BUILD_BENCH "Build the Google Benchmark binary" ON)
option(RATBODY_BUILD_PYTHON "Build the Python module (pybind11; python/)" ON)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release)
endif()
include(GNUInstallDirs)
# `make test-asan` / `make test-tsan`: RATBODY_SANITIZE=address|thread instruments the whole tree.
include(cmake/Sanitizers.cmake)
# Installed programs find the installed library next to them.
set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")

find_package(Vulkan REQUIRED)
find_package(Threads REQUIRED)

# ---- shaders: shaders/*.comp -> SPIR-V (glslc) -> spirv-val -> embedded C++ arrays ----------------------
include(cmake/Shaders.cmake)
ratbody_embed_shaders(RATBODY_SHADER_SOURCES)

# ---- the library ------------------------------------------------------------------------------------
add_library(ratbody SHARED)
add_library(ratbody::ratbody ALIAS ratbody)
set_target_properties(ratbody PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})
target_compile_options(ratbody PRIVATE -Wall -Wextra -Wno-missing-field-initializers)
target_include_directories(ratbody
  PUBLIC  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src ${CMAKE_CURRENT_SOURCE_DIR})
target_sources(ratbody PRIVATE ${RATBODY_SHADER_SOURCES})
target_link_libraries(ratbody PRIVATE Vulkan::Vulkan Threads::Threads)
# Eigen is part of the public API (the geometry, model and splat headers take and return Eigen types).
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
target_link_libraries(ratbody PUBLIC Eigen3::Eigen)

# kernels_ref/: the CPU reference of every kernel (plain code, the truth the shaders are tested against).
file(GLOB RATBODY_REF_SOURCES CONFIGURE_DEPENDS kernels_ref/*.cpp)
target_sources(ratbody PRIVATE ${RATBODY_REF_SOURCES})

# What every part uses: writing a file through a temporary (include/ratbody/atomic_file.hpp).
target_sources(ratbody PRIVATE src/atomic_file.cpp)

# One folder per part under src/, lowest first (docs/architecture.md): a part uses only the parts before it.
# Each part's CMakeLists.txt adds its sources and private dependencies.
foreach(part gpu backend nn geom data io model splat capture eval sim)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/src/${part}/CMakeLists.txt)
    add_subdirectory(src/${part})
  endif()
endforeach()

# ---- the command-line tool --------------------------------------------------------------------------
file(GLOB RATBODY_CLI_SOURCES CONFIGURE_DEPENDS src/cli/*.cpp)
add_executable(ratbody_cli ${RATBODY_CLI_SOURCES})
set_target_properties(ratbody_cli PROPERTIES OUTPUT_NAME ratbody)
target_include_directories(ratbody_cli PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(ratbody_cli PRIVATE ratbody)
# `ratbody --version` and predict's outputs name the version and, in a git checkout, the commit: a header
# rewritten at every build only when that changes (cmake/Version.cmake); a tarball build has the version alone.
add_custom_target(ratbody_version
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR} -DVERSION=${PROJECT_VERSION}
          -DOUT=${CMAKE_CURRENT_BINARY_DIR}/generated/ratbody_version.hpp -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/Version.cmake
  BYPRODUCTS ${CMAKE_CURRENT_BINARY_DIR}/generated/ratbody_version.hpp
  COMMENT "" VERBATIM)
add_dependencies(ratbody_cli ratbody_version)
target_include_directories(ratbody_cli PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)

# ---- install: headers, library, CMake package (find_package(ratbody)) ------------------------------
include(CMakePackageConfigHelpers)
install(TARGETS ratbody ratbody_cli EXPORT ratbodyTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT ratbodyTargets NAMESPACE ratbody:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/ratbody)
configure_package_config_file(cmake/ratbodyConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/ratbodyConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/ratbody)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/ratbodyConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/ratbodyConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/ratbodyConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/ratbody)

if(RATBODY_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(RATBODY_BUILD_BENCH)
  add_subdirectory(bench)
endif()
# After the tests: the module's tests (pytest) are registered with them.
if(RATBODY_BUILD_PYTHON)
  add_subdirectory(python)
endif()

# The libFuzzer binaries, one per reader (targets.hpp): a project of its own, configured by `make fuzz` with
# clang (Debian's clang-14 and libclang-rt-14-dev, the Makefile's FUZZ_PACKAGES). Only the sources the readers
# need are compiled, with ASan + UBSan and libFuzzer's coverage, not the whole library.
cmake_minimum_required(VERSION 3.25)
project(ratbody_fuzz LANGUAGES C CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "tests/fuzz needs clang (libFuzzer): configure with CXX=clang++-14 (make fuzz does)")
endif()
get_filename_component(ROOT ${CMAKE_CURRENT_SOURCE_DIR}/../.. ABSOLUTE)

# Every target's name; fuzz_main.cpp aborts on one targets.cpp does not know.
set(RATBODY_FUZZ_TARGETS anipose_csv dlc_csv dlc_h5 sleap_h5 dannce_mat keypoints_auto keypoint_map dataset_folder
    calibration_toml safetensors ply obj surface_csv surface_h5)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(PkgConfig REQUIRED)
pkg_check_modules(MATIO REQUIRED matio)

set(sanitize -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
add_library(ratbody_readers STATIC
  ${ROOT}/src/atomic_file.cpp
  ${ROOT}/src/io/io_util.cpp ${ROOT}/src/io/keypoints.cpp ${ROOT}/src/io/keypoints_csv.cpp
  ${ROOT}/src/io/keypoints_dannce.cpp ${ROOT}/src/io/keypoints_h5.cpp ${ROOT}/src/io/keypoints_ratbody.cpp
  ${ROOT}/src/io/safetensors.cpp ${ROOT}/src/io/surface.cpp
  ${ROOT}/src/data/dataset.cpp ${ROOT}/src/data/calibration.cpp
  ${ROOT}/src/geom/mesh_io.cpp ${ROOT}/src/geom/mesh.cpp
  targets.cpp)
target_include_directories(ratbody_readers PUBLIC ${ROOT}/include ${ROOT}/src ${ROOT}/tests
  ${HDF5_INCLUDE_DIRS} ${MATIO_INCLUDE_DIRS})
target_compile_definitions(ratbody_readers PUBLIC RATBODY_SOURCE_DIR="${ROOT}" ${HDF5_DEFINITIONS})
target_compile_options(ratbody_readers PUBLIC -g -O1 -fsanitize=fuzzer-no-link ${sanitize})
target_link_libraries(ratbody_readers PUBLIC Eigen3::Eigen ${HDF5_C_LIBRARIES} ${MATIO_LINK_LIBRARIES})

foreach(t ${RATBODY_FUZZ_TARGETS})
  add_executable(fuzz_${t} fuzz_main.cpp)
  target_compile_definitions(fuzz_${t} PRIVATE RATBODY_FUZZ_TARGET="${t}")
  target_link_libraries(fuzz_${t} PRIVATE ratbody_readers)
  target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer ${sanitize})
endforeach()

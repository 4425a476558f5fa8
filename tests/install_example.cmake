# Installs the build into a scratch prefix, builds examples/link_against_install against it with
# find_package(ratbody), and runs the program. Fails on any step.
set(prefix ${BUILD_DIR}/install-test/prefix)
set(ex_build ${BUILD_DIR}/install-test/example)
file(REMOVE_RECURSE ${BUILD_DIR}/install-test)
foreach(step
    "${CMAKE_COMMAND};--install;${BUILD_DIR};--prefix;${prefix}"
    "${CMAKE_COMMAND};-S;${SOURCE_DIR}/examples/link_against_install;-B;${ex_build};-DCMAKE_PREFIX_PATH=${prefix}"
    "${CMAKE_COMMAND};--build;${ex_build}"
    "${ex_build}/link_against_install")
  execute_process(COMMAND ${step} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "step failed (${rc}): ${step}\n${out}\n${err}")
  endif()
endforeach()
message(STATUS "${out}")

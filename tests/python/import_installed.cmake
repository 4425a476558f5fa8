# Installs the build into a scratch prefix and imports the Python package from there (its run path must find the
# installed libratbody.so, not the build tree's). Fails on any step.
set(prefix ${BUILD_DIR}/install-test-python/prefix)
file(REMOVE_RECURSE ${BUILD_DIR}/install-test-python)
execute_process(COMMAND ${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${prefix} RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "cmake --install failed (${rc}): ${err}")
endif()
set(check "import ratbody, ratbody._ratbody as m, os; p = os.path.realpath(m.__file__); assert p.startswith(os.path.realpath('${prefix}')), p; \
print('imported', p, ratbody.__version__); print([l for l in open('/proc/self/maps') if 'libratbody' in l][0].split()[-1])")
# From the prefix, so that the current directory (python -c puts it first on sys.path) holds no other ratbody.
execute_process(COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${prefix}/${PACKAGE_DIR} ${PYTHON} -c "${check}" WORKING_DIRECTORY ${prefix}
  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "import from ${prefix}/${PACKAGE_DIR} failed (${rc}):\n${out}\n${err}")
endif()
if(NOT out MATCHES "${prefix}/lib[^\n]*/libratbody\\.so")
  message(FATAL_ERROR "the installed module loaded a libratbody.so outside the prefix:\n${out}")
endif()
message(STATUS "${out}")

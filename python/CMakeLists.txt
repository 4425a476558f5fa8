# The Python module: `import ratbody` (python/ratbody/__init__.py over the pybind11 extension ratbody._ratbody),
# built into ${CMAKE_BINARY_DIR}/python/ratbody (PYTHONPATH=build/python) and installed with the library.
#
# Debian's interpreter: its numpy and pytest are the ones the Makefile installs; a python3 earlier in PATH (pyenv's,
# a virtual environment's) may have neither. Give -DPython3_EXECUTABLE=... to build for another.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "the Python the module is built for and its tests run with")
endif()
find_package(Python3 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 2.6 REQUIRED CONFIG)

set(RATBODY_PYTHON_DIR ${CMAKE_BINARY_DIR}/python CACHE INTERNAL "where the built module's package lies (PYTHONPATH)")
# NO_EXTRAS: no link-time optimisation (minutes on two cores) and no strip.
pybind11_add_module(ratbody_python MODULE NO_EXTRAS module.cpp bind_keypoints.cpp bind_model.cpp prediction.cpp)
set_target_properties(ratbody_python PROPERTIES OUTPUT_NAME _ratbody LIBRARY_OUTPUT_DIRECTORY ${RATBODY_PYTHON_DIR}/ratbody)
target_compile_options(ratbody_python PRIVATE -Wall -Wextra)
target_compile_definitions(ratbody_python PRIVATE RATBODY_VERSION="${PROJECT_VERSION}")
target_include_directories(ratbody_python PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ratbody_python PRIVATE ratbody)
configure_file(ratbody/__init__.py ${RATBODY_PYTHON_DIR}/ratbody/__init__.py COPYONLY)

# Installed beside the library: PREFIX/lib/python3.X/dist-packages/ratbody (on Debian's sys.path for /usr/local),
# finding libratbody.so in PREFIX/${CMAKE_INSTALL_LIBDIR} by a relative run path.
set(RATBODY_PYTHON_INSTALL_DIR lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages
    CACHE STRING "where `cmake --install` puts the Python package, under the prefix")
file(RELATIVE_PATH _to_lib /${RATBODY_PYTHON_INSTALL_DIR}/ratbody /${CMAKE_INSTALL_LIBDIR})
set_target_properties(ratbody_python PROPERTIES INSTALL_RPATH "$ORIGIN/${_to_lib}")
install(TARGETS ratbody_python LIBRARY DESTINATION ${RATBODY_PYTHON_INSTALL_DIR}/ratbody)
install(FILES ratbody/__init__.py DESTINATION ${RATBODY_PYTHON_INSTALL_DIR}/ratbody)

# ---- tests (ctest): pytest over tests/python, the example script, the installed package ------------------------
if(RATBODY_BUILD_TESTS)
  set(_fixture ${CMAKE_BINARY_DIR}/tests/python_fixture)
  add_test(NAME python.fixture_model
    COMMAND ${CMAKE_COMMAND} -DCLI=$<TARGET_FILE:ratbody_cli> -DOUT=${_fixture}
            -DDANNCE=${CMAKE_SOURCE_DIR}/../shared/fixtures/dannce/save_data_AVG.mat -DMAPS=${CMAKE_SOURCE_DIR}/assets/maps
            -P ${CMAKE_SOURCE_DIR}/tests/python/make_fixture_model.cmake)
  set_tests_properties(python.fixture_model PROPERTIES FIXTURES_SETUP python_model TIMEOUT 600 ENVIRONMENT "LP_NUM_THREADS=2")

  set(_env "PYTHONPATH=${RATBODY_PYTHON_DIR}" "LP_NUM_THREADS=2" "RATBODY_VALIDATION=1"
      "RATBODY_TEST_MODEL=${_fixture}/model.safetensors" "RATBODY_TEST_DATA=${_fixture}/data"
      "RATBODY_TEST_MODEL_NO_EYES=${_fixture}/no_eyes.safetensors"
      "RATBODY_CLI=$<TARGET_FILE:ratbody_cli>" "RATBODY_SOURCE_DIR=${CMAKE_SOURCE_DIR}"
      "RATBODY_SHARED_DIR=${CMAKE_SOURCE_DIR}/../shared")
  # -p no:cacheprovider: nothing written into the checkout.
  add_test(NAME python.pytest
    COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider --basetemp=${CMAKE_BINARY_DIR}/tests/python_pytest
            ${CMAKE_SOURCE_DIR}/tests/python)
  set_tests_properties(python.pytest PROPERTIES FIXTURES_REQUIRED python_model TIMEOUT 600 ENVIRONMENT "${_env}")

  add_test(NAME python.example_plot_dannce_frame
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_SOURCE_DIR}/examples/python/plot_dannce_frame.py
            --model ${_fixture}/model.safetensors --out ${CMAKE_BINARY_DIR}/tests/python_example/dannce_frame.png)
  set_tests_properties(python.example_plot_dannce_frame PROPERTIES FIXTURES_REQUIRED python_model TIMEOUT 600
    ENVIRONMENT "${_env}" PASS_REGULAR_EXPRESSION "wrote .*dannce_frame\\.png")

  # The package as `cmake --install` lays it out: imported from the scratch prefix, not the build tree.
  add_test(NAME python.installed_package_imports
    COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${CMAKE_BINARY_DIR} -DPYTHON=${Python3_EXECUTABLE}
            -DPACKAGE_DIR=${RATBODY_PYTHON_INSTALL_DIR} -P ${CMAKE_SOURCE_DIR}/tests/python/import_installed.cmake)
  set_tests_properties(python.installed_package_imports PROPERTIES TIMEOUT 600)
endif()

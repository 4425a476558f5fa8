# workflows/Snakefile run on the shared fixtures with --cores 2 (tests/workflow/test_snakefile.py): Debian's
# snakemake and pytest (the Makefile's PACKAGES), so Debian's python3. Label: workflow (ctest -L workflow).
find_program(RATBODY_SNAKEMAKE snakemake)
if(NOT RATBODY_SNAKEMAKE OR NOT EXISTS /usr/bin/python3)
  message(WARNING "snakemake or /usr/bin/python3 not found: the workflow test (workflow.snakemake) is not registered (make deps installs them)")
  return()
endif()
add_test(NAME workflow.snakemake
  COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider --basetemp=${CMAKE_CURRENT_BINARY_DIR}/pytest
          ${CMAKE_CURRENT_SOURCE_DIR}/test_snakefile.py)
set_tests_properties(workflow.snakemake PROPERTIES LABELS workflow TIMEOUT 600
  ENVIRONMENT "RATBODY_CLI=$<TARGET_FILE:ratbody_cli>;RATBODY_SHARED_DIR=${CMAKE_SOURCE_DIR}/../shared")

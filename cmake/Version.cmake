# Writes OUT, the header behind `ratbody --version` and predict's provenance (src/cli/version.cpp): VERSION
# (PROJECT_VERSION) and, in a git checkout, the commit (with "-dirty" when tracked files differ from it). Run at
# every build by the target ratbody_version; the file is rewritten only when its text changes, so nothing
# recompiles otherwise. Outside a git checkout (a release tarball) the commit is empty.
set(commit "")
find_program(RATBODY_GIT git)
if(RATBODY_GIT AND EXISTS "${SOURCE_DIR}/.git")
  execute_process(COMMAND ${RATBODY_GIT} -C ${SOURCE_DIR} rev-parse --short=12 HEAD
    OUTPUT_VARIABLE commit OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    set(commit "")
  else()
    execute_process(COMMAND ${RATBODY_GIT} -C ${SOURCE_DIR} status --porcelain --untracked-files=no
      OUTPUT_VARIABLE changes ERROR_QUIET RESULT_VARIABLE rc)
    if(rc EQUAL 0 AND NOT changes STREQUAL "")
      string(APPEND commit "-dirty")
    endif()
  endif()
endif()
set(text "// Made by cmake/Version.cmake: do not edit.\n#define RATBODY_VERSION \"${VERSION}\"\n#define RATBODY_COMMIT \"${commit}\"\n")
if(EXISTS "${OUT}")
  file(READ "${OUT}" old)
else()
  set(old "")
endif()
if(NOT old STREQUAL text)
  file(WRITE "${OUT}" "${text}")
endif()

# cmake -DSOURCE_DIR=<repo> [-DFIXTURE=ON] -P CheckLayering.cmake: the layering of docs/architecture.md, checked over the
# include lines (run by ctest as layering.parts_use_only_lower_parts). It fails when
#   - a file of part P (src/P/, include/ratbody/P/) includes the public header of a part above P;
#   - a file outside src/Q/ includes a private header of part Q ("Q/x.hpp", i.e. src/Q/x.hpp);
#   - the library outside src/backend/ includes kernels_ref/ (the references are the tests' oracle);
#   - an entry of the list of known exceptions below no longer occurs (take it off the list).
# FIXTURE=ON checks a small made-up tree instead (the test that the check can fail): no known exceptions, no
# minimum number of include lines.
set(parts gpu backend nn geom data io model splat capture eval sim cli)

# Known exceptions, each a debt of issue 21 ("The house in order") to pay off, not a rule:
#  - the Vulkan backend records through gpu's internal buffer, pipeline and recorder classes;
#  - tests and the ARAP benchmark reach into the simulator's and gpu's internals (issue 21 item 3: testing headers);
#  - test_cli_predict and test_cli_args test the CLI's option parsers and progress line through cli's own headers (a
#    program's parts have no public headers: a testing header of cli, or the parsers in the library, would pay this off);
#  - test_reliability_gpu_limits makes buffers over the device's limits through gpu's Buffer and Device (a testing
#    header of gpu would pay this off).
set(known
  "src/backend/vk_backend.cpp -> gpu/buffer.hpp"
  "src/backend/vk_backend.cpp -> gpu/pipeline.hpp"
  "src/backend/vk_backend.cpp -> gpu/recorder.hpp"
  "bench/bench_arap.cpp -> sim/assets.hpp"
  "bench/bench_arap.cpp -> sim/skin.hpp"
  "tests/test_cli_predict.cpp -> cli/args.hpp"
  "tests/test_cli_predict.cpp -> cli/predict_inputs.hpp"
  "tests/test_cli_predict.cpp -> cli/progress.hpp"
  "tests/test_cli_args.cpp -> cli/args.hpp"
  "tests/test_reliability_gpu_limits.cpp -> gpu/buffer.hpp"
  "tests/test_reliability_gpu_limits.cpp -> gpu/device.hpp"
  "tests/support/welded_rat.hpp -> sim/assets.hpp"
  "tests/support/welded_rat.hpp -> sim/skin.hpp"
  "tests/test_capture_semi_auto.cpp -> sim/behaviour.hpp"
  "tests/test_capture_semi_auto.cpp -> sim/individual.hpp"
  "tests/test_geom_render.cpp -> sim/assets.hpp"
  "tests/test_geom_render.cpp -> sim/skin.hpp"
  "tests/test_gpu_context.cpp -> gpu/device.hpp"
  "tests/test_gpu_context.cpp -> gpu/pipeline.hpp"
  "tests/test_model_template_canonical.cpp -> sim/rig.hpp"
  "tests/test_sim_behaviour.cpp -> sim/behaviour.hpp"
  "tests/test_sim_behaviour.cpp -> sim/observe.hpp"
  "tests/test_sim_behaviour.cpp -> sim/seeds.hpp"
  "tests/test_sim_dataset.cpp -> sim/behaviour.hpp"
  "tests/test_sim_dataset.cpp -> sim/dome.hpp"
  "tests/test_sim_dataset.cpp -> sim/individual.hpp"
  "tests/test_sim_dataset.cpp -> sim/observe.hpp"
  "tests/test_sim_dataset.cpp -> sim/seeds.hpp"
  "tests/test_sim_dome.cpp -> sim/dome.hpp"
  "tests/test_sim_rodent.cpp -> sim/assets.hpp"
  "tests/test_sim_rodent.cpp -> sim/individual.hpp"
  "tests/test_sim_rodent.cpp -> sim/mjcf.hpp"
  "tests/test_sim_rodent.cpp -> sim/rig.hpp"
  "tests/test_sim_rodent.cpp -> sim/skeleton.hpp"
  "tests/test_sim_rodent.cpp -> sim/skin.hpp"
  "tests/test_sim_rodent.cpp -> sim/skinning.hpp")

if(FIXTURE)
  set(known "")
endif()

file(GLOB_RECURSE files RELATIVE ${SOURCE_DIR}
  ${SOURCE_DIR}/src/*.cpp ${SOURCE_DIR}/src/*.hpp ${SOURCE_DIR}/include/*.hpp
  ${SOURCE_DIR}/tests/*.cpp ${SOURCE_DIR}/tests/*.hpp ${SOURCE_DIR}/bench/*.cpp ${SOURCE_DIR}/bench/*.hpp)
set(problems "")
set(seen "")
set(checked 0)
foreach(f ${files})
  # The part a file belongs to: src/P/..., include/ratbody/P/...; tests/, bench/ and top-level files have none.
  set(part "")
  if(f MATCHES "^src/([a-z_]+)/")
    set(part ${CMAKE_MATCH_1})
  elseif(f MATCHES "^include/ratbody/([a-z_]+)/")
    set(part ${CMAKE_MATCH_1})
  endif()
  list(FIND parts "${part}" rank)
  file(STRINGS ${SOURCE_DIR}/${f} lines REGEX "^#include \"")
  foreach(line ${lines})
    if(NOT line MATCHES "^#include \"([^\"]+)\"")
      continue()
    endif()
    set(inc ${CMAKE_MATCH_1})
    math(EXPR checked "${checked} + 1")
    set(bad "")
    if(inc MATCHES "^kernels_ref/")
      if(f MATCHES "^(src|include)/" AND NOT f MATCHES "^src/backend/")
        set(bad "the library includes a kernel reference")
      endif()
    elseif(inc MATCHES "^ratbody/([a-z_]+)/")
      list(FIND parts ${CMAKE_MATCH_1} q)
      if(rank GREATER_EQUAL 0 AND q GREATER rank)
        set(bad "part ${part} uses part ${CMAKE_MATCH_1}, which is above it")
      endif()
    elseif(inc MATCHES "^([a-z_]+)/")
      set(q ${CMAKE_MATCH_1})
      list(FIND parts ${q} qi)
      if(qi GREATER_EQUAL 0 AND NOT f MATCHES "^src/${q}/")
        set(bad "a private header of part ${q} used outside it")
      endif()
    endif()
    if(bad)
      set(entry "${f} -> ${inc}")
      list(FIND known "${entry}" k)
      if(k GREATER_EQUAL 0)
        list(APPEND seen "${entry}")
      else()
        string(APPEND problems "  ${entry}: ${bad}\n")
      endif()
    endif()
  endforeach()
endforeach()
foreach(entry ${known})
  list(FIND seen "${entry}" k)
  if(k LESS 0)
    string(APPEND problems "  ${entry}: listed as a known exception in cmake/CheckLayering.cmake but no longer there; take it off the list\n")
  endif()
endforeach()
if(checked LESS 100 AND NOT FIXTURE)
  message(FATAL_ERROR "layering: only ${checked} include lines found under ${SOURCE_DIR}: wrong SOURCE_DIR?")
endif()
if(problems)
  message(FATAL_ERROR "layering (docs/architecture.md) broken:\n${problems}")
endif()
list(LENGTH known nknown)
message(STATUS "layering: ${checked} include lines checked, ${nknown} known exceptions")

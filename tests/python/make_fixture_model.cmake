# The Python tests' model (ctest fixture python_model): the small model tests/test_cli_pipeline.cpp trains for the
# CLI tests, made the same way with the built tool: a 120-frame simulated dataset, 3 epochs of a tiny network.
#   cmake -DCLI=path/to/ratbody -DOUT=dir -P make_fixture_model.cmake   ->  OUT/data, OUT/model.safetensors
file(REMOVE_RECURSE ${OUT})
foreach(step
    "${CLI};simulate;--out;${OUT}/data;--frames;120"
    "${CLI};train;--data;${OUT}/data;--split;D1-a;--out;${OUT}/model.safetensors;--epochs;3;--d;16;--heads;2;--layers;1;--hidden;32;--arap-iterations;2;--ct-every;2;--initial-guess;arap")
  execute_process(COMMAND ${step} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "step failed (${rc}): ${step}\n${out}\n${err}")
  endif()
endforeach()
message(STATUS "${OUT}/model.safetensors")

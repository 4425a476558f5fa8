# The Python tests' models (ctest fixture python_model), made with the built tool as the CLI tests make theirs:
#   OUT/model.safetensors     tests/test_cli_pipeline.cpp's: a 120-frame simulated dataset (OUT/data), 3 epochs
#   OUT/no_eyes.safetensors   tests/test_cli_predict.cpp's: the DANNCE fixture imported (no eyes: 8 keypoints), 1 epoch
#   cmake -DCLI=path/to/ratbody -DOUT=dir -DDANNCE=save_data_AVG.mat -DMAPS=assets/maps -P make_fixture_model.cmake
file(REMOVE_RECURSE ${OUT})
foreach(step
    "${CLI};simulate;--out;${OUT}/data;--frames;120"
    "${CLI};train;--data;${OUT}/data;--split;D1-a;--out;${OUT}/model.safetensors;--epochs;3;--d;16;--heads;2;--layers;1;--hidden;32;--arap-iterations;2;--ct-every;2;--initial-guess;arap"
    "${CLI};import;--keypoints;${DANNCE};--map;${MAPS}/dannce_mouse22_markers.json;--out;${OUT}/dannce;--fps;50;--age-weeks;12"
    "${CLI};train;--data;${OUT}/dannce;--split;D1-a;--out;${OUT}/no_eyes.safetensors;--epochs;1;--d;16;--heads;2;--layers;1;--hidden;32;--arap-iterations;2;--ct-every;0")
  execute_process(COMMAND ${step} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "step failed (${rc}): ${step}\n${out}\n${err}")
  endif()
endforeach()
message(STATUS "${OUT}/model.safetensors, ${OUT}/no_eyes.safetensors")

"""Bad input raises ratbody.InputError (a ValueError) with the library's message, the one the CLI prints."""
import numpy as np
import pytest

import ratbody


def cli_message(cli, *args):
    """The message `ratbody predict ...` exits with (code 2, the line after 'ratbody predict: ')."""
    code, out = cli("predict", *args)
    assert code == 2, out
    line = next(line for line in out.splitlines() if line.startswith("ratbody predict: "))
    return line[len("ratbody predict: "):]


def test_input_errors_are_value_errors():
    assert issubclass(ratbody.InputError, ValueError)
    assert issubclass(ratbody.GpuError, RuntimeError)


def test_a_file_that_is_not_a_model_gives_the_clis_message(cli, dannce_file, dannce_map, tmp_path):
    bad = tmp_path / "not_a_model.safetensors"
    bad.write_bytes(b"xx")
    expected = cli_message(cli, "--model", bad, "--keypoints", dannce_file, "--map", dannce_map, "--backend", "ref",
                           "--out", tmp_path / "out")
    with pytest.raises(ratbody.InputError) as e:
        ratbody.Model(bad, backend="ref")
    assert str(e.value) == expected
    assert "not_a_model.safetensors" in expected


def test_a_garbled_keypoint_file_gives_the_clis_message(cli, model_path, tmp_path):
    bad = tmp_path / "pose3d.csv"
    bad.write_text("snout_x,snout_y,fnum\n1,2\n")
    expected = cli_message(cli, "--model", model_path, "--keypoints", bad, "--backend", "ref", "--out", tmp_path / "out")
    with pytest.raises(ratbody.InputError) as e:
        ratbody.read_keypoints(bad)
    assert str(e.value) == expected
    assert "pose3d.csv" in expected


def test_a_file_without_names_and_no_map_gives_the_clis_message(cli, model_path, dannce_file, tmp_path):
    expected = cli_message(cli, "--model", model_path, "--keypoints", dannce_file, "--backend", "ref", "--out", tmp_path / "out")
    with pytest.raises(ratbody.InputError) as e:
        ratbody.read_keypoints(dannce_file)
    assert str(e.value) == expected


@pytest.mark.parametrize("option,value", [("format", "pdf"), ("units", "inch"), ("up", "sideways")])
def test_bad_reading_options_give_the_clis_message(cli, model_path, dannce_file, dannce_map, tmp_path, option, value):
    expected = cli_message(cli, "--model", model_path, "--keypoints", dannce_file, "--map", dannce_map, f"--{option}", value,
                           "--backend", "ref", "--out", tmp_path / "out")
    with pytest.raises(ratbody.InputError) as e:
        ratbody.read_keypoints(dannce_file, map=dannce_map, **{option: value})
    assert str(e.value) == expected
    assert value in expected


def test_a_missing_map_file_is_named(dannce_file, tmp_path):
    with pytest.raises(ratbody.InputError, match="no_such_map.json"):
        ratbody.read_keypoints(dannce_file, map=tmp_path / "no_such_map.json")


def test_bad_backends_and_devices_are_named(model_path):
    with pytest.raises(ratbody.InputError, match="backend must be vk or ref, got 'cuda'"):
        ratbody.Model(model_path, backend="cuda")
    with pytest.raises(ratbody.InputError, match="no_such_gpu"):
        ratbody.Model(model_path, backend="vk", device="no_such_gpu")
    with pytest.raises(ratbody.InputError, match="ref backend runs on the CPU"):
        ratbody.Model(model_path, backend="ref", device="0")


@pytest.fixture(scope="module")
def model(model_path):
    return ratbody.Model(model_path, backend="ref")


def test_keypoint_arrays_of_the_wrong_shape_are_refused(model):
    with pytest.raises(ratbody.InputError, match=r"shape \(4, 9, 3\); the model takes frames x 10 x 3"):
        model.predict(np.zeros((4, 9, 3)))
    with pytest.raises(ratbody.InputError, match=r"shape \(10, 3\)"):
        model.predict(np.zeros((10, 3)))
    with pytest.raises(ratbody.InputError, match="no frames"):
        model.predict(np.zeros((0, 10, 3)))
    with pytest.raises(ratbody.InputError, match="array of numbers"):
        model.predict("keypoints.csv")


def test_bad_values_and_arguments_are_refused(model):
    xyz = np.zeros((3, 10, 3))
    xyz[1, 4, 2] = np.inf
    with pytest.raises(ratbody.InputError, match="keypoint 4 of frame 1 is infinite"):
        model.predict(xyz)
    with pytest.raises(ratbody.InputError, match="frame number 7 is given twice"):
        model.predict(np.zeros((3, 10, 3)), frames=[7, 8, 7])
    with pytest.raises(ratbody.InputError, match="2 frame numbers for 3 frames"):
        model.predict(np.zeros((3, 10, 3)), frames=[1, 2])
    with pytest.raises(ratbody.InputError, match="smooth must be None, 'auto' or a sigma"):
        model.predict(np.zeros((3, 10, 3)), smooth="gaussian")
    with pytest.raises(ratbody.InputError, match=r"sigma must be in \[0, 1000\]"):
        model.predict(np.zeros((3, 10, 3)), smooth=-1)

"""Model.predict against `ratbody predict` on the same files, missing keypoints, new rats, and the GIL."""
import re
import threading
import time

import numpy as np
import pytest

import ratbody
from keypoint_files import write_anipose_csv
from surface_files import read_ply_vertices, read_surface_csv, read_surface_csv_spread


@pytest.fixture(scope="module")
def vk_model(model_path):
    return ratbody.Model(model_path, backend="vk")


@pytest.fixture(scope="module")
def ref_model(model_path):
    return ratbody.Model(model_path, backend="ref")


@pytest.fixture(scope="module")
def dannce(dannce_file, dannce_map):
    return ratbody.read_keypoints(dannce_file, map=dannce_map)


def part_of(keypoints, frames, path):
    """The first `frames` frames of a track as an Anipose CSV in the model's keypoint names (no map needed): a file
    the CLI and Python both read, short enough for a test (meshes take about 0.1 s a frame on a loaded 2-core VM).
    Read it with up +z: it is +z up (read so), but a few frames are too few for the automatic up check."""
    write_anipose_csv(path, keypoints.names, keypoints.xyz[:frames], fnum=keypoints.frames[:frames])
    return path


@pytest.fixture(scope="module")
def dannce_part(dannce, tmp_path_factory):
    return part_of(dannce, 60, tmp_path_factory.mktemp("dannce_part") / "dannce_60.csv")


def expect_equals_cli_output(pred, out_dir, meshes):
    """Every frame of the CLI's surface.csv is a predicted frame with the same float32 points, bit for bit; the
    frames it leaves out are the ones Python did not predict; the meshes' vertices are the same numbers."""
    cli_frames = read_surface_csv(out_dir / "surface.csv", pred.point_names)
    assert sorted(cli_frames) == [int(f) for f, ok in zip(pred.frames, pred.predicted) if ok]
    assert len(cli_frames) > len(pred) // 2
    for i, f in enumerate(pred.frames):
        if pred.predicted[i]:
            np.testing.assert_array_equal(pred.points[i], cli_frames[int(f)], err_msg=f"frame {f}")
        else:
            assert np.isnan(pred.points[i]).all()
    if not meshes:
        return
    checked = 0
    for i in np.flatnonzero(pred.predicted)[::10]:
        v = read_ply_vertices(out_dir / "meshes" / f"mesh_{int(pred.frames[i]):06d}.ply")
        np.testing.assert_array_equal(pred.vertices[i].astype(np.float64), v, err_msg=f"frame {pred.frames[i]}")
        checked += 1
    assert checked >= 3


def test_points_and_meshes_equal_the_cli_on_dannce_frames(vk_model, dannce_part, model_path, cli, tmp_path):
    code, out = cli("predict", "--model", model_path, "--keypoints", dannce_part, "--up", "+z", "--meshes",
                    "--out", tmp_path / "cli")
    assert code == 0, out
    kp = ratbody.read_keypoints(dannce_part, up="+z")
    pred = vk_model.predict(kp, meshes=True)
    assert vk_model.validation_messages() == []
    assert pred.new_rat and pred.guises >= 1
    assert pred.points.shape == (len(kp), len(vk_model.point_names), 3)
    assert pred.vertices.shape == (len(kp), vk_model.num_vertices, 3)
    assert pred.faces.shape[1] == 3 and pred.faces.min() == 0 and pred.faces.max() == vk_model.num_vertices - 1
    expect_equals_cli_output(pred, tmp_path / "cli", meshes=True)


def test_ref_backend_a_met_rat_and_smoothing_equal_the_cli_on_sleap_frames(ref_model, fixtures_dir, source_dir,
                                                                          model_path, cli, tmp_path):
    sleap = ratbody.read_keypoints(fixtures_dir / "sleap_anipose" / "mouse_points3d.h5",
                                   map=source_dir / "assets" / "maps" / "sleap_mouse34.json", up="-y")
    path = part_of(sleap, 100, tmp_path / "sleap_100.csv")
    rat = ref_model.rats[0]
    code, out = cli("predict", "--model", model_path, "--keypoints", path, "--backend", "ref", "--up", "+z",
                    "--individual", rat, "--smooth-keypoints", "1.5", "--out", tmp_path / "cli")
    assert code == 0, out
    pred = ref_model.predict(ratbody.read_keypoints(path, up="+z"), individual=rat, smooth=1.5)
    assert not pred.new_rat and pred.guises == 0
    assert pred.smoothing_sigma == [1.5] * 10
    expect_equals_cli_output(pred, tmp_path / "cli", meshes=False)


def test_a_model_without_eyes_takes_its_keypoints_by_name_as_the_cli(no_eyes_model_path, dannce_part, cli, tmp_path):
    model = ratbody.Model(no_eyes_model_path, backend="ref")
    assert len(model.keypoint_names) == 8 and "eye_left" not in model.keypoint_names
    code, out = cli("predict", "--model", no_eyes_model_path, "--keypoints", dannce_part, "--up", "+z", "--backend", "ref",
                    "--out", tmp_path / "cli")
    assert code == 0, out
    kp = ratbody.read_keypoints(dannce_part, up="+z")  # the 10 model names, the eyes missing
    pred = model.predict(kp)
    expect_equals_cli_output(pred, tmp_path / "cli", meshes=False)
    # An array is in the model's own order: 8 keypoints, not 10.
    eight = np.array(kp.xyz)[:, [kp.names.index(n) for n in model.keypoint_names]]
    np.testing.assert_array_equal(model.predict(eight, frames=list(kp.frames)).points, pred.points)
    with pytest.raises(ratbody.InputError, match=r"shape \(60, 10, 3\); the model takes frames x 8 x 3"):
        model.predict(np.array(kp.xyz))


def test_an_array_with_frame_numbers_predicts_as_its_keypoints(ref_model, dannce_part):
    dannce = ratbody.read_keypoints(dannce_part, up="+z")
    a = ref_model.predict(dannce)
    b = ref_model.predict(np.array(dannce.xyz, dtype=np.float64), frames=list(dannce.frames))
    np.testing.assert_array_equal(a.points, b.points)
    np.testing.assert_array_equal(a.frames, b.frames)
    c = ref_model.predict(np.array(dannce.xyz))  # frames 0, 1, ...: the same points
    np.testing.assert_array_equal(c.frames, np.arange(len(dannce)))
    np.testing.assert_array_equal(a.points, c.points)


def test_missing_keypoints_are_nan_and_frames_without_enough_are_not_predicted(ref_model, dannce):
    xyz = np.array(dannce.xyz[:12], dtype=np.float64)
    assert not np.isnan(xyz[0, 0]).any()  # the nose is there in frame 0
    xyz[3] = np.nan                       # a frame with no keypoints
    xyz[5, 0] = np.nan                    # the nose missing
    one_coordinate = xyz.copy()
    one_coordinate[5, 0] = [np.nan, 1.0, 2.0]  # a NaN coordinate makes the keypoint missing, like three
    pred = ref_model.predict(xyz)
    assert not pred.predicted[3] and np.isnan(pred.points[3]).all()
    assert pred.predicted[5] and np.isfinite(pred.points[5]).all()
    np.testing.assert_array_equal(ref_model.predict(one_coordinate).points, pred.points)
    # Without its nose frame 5 is predicted otherwise than with it: the missing keypoint was not read as 0.
    full = ref_model.predict(np.array(dannce.xyz[:12], dtype=np.float64))
    assert np.abs(full.points[5] - pred.points[5]).max() > 0.01
    xyz[5, 0] = 0.0
    assert np.abs(ref_model.predict(xyz).points[5] - pred.points[5]).max() > 0.01


def test_a_new_rat_leaves_the_model_as_it_was(ref_model, dannce_part):
    dannce = ratbody.read_keypoints(dannce_part, up="+z")
    rats = list(ref_model.rats)
    first = ref_model.predict(dannce, individual="someone_new").points
    assert ref_model.rats == rats
    np.testing.assert_array_equal(ref_model.predict(dannce, individual="someone_new").points, first)


def test_predict_releases_the_gil(ref_model, dannce_part):
    """While one thread predicts, another runs Python: it could not if predict held the GIL (the longest pause of the
    main thread would be the whole prediction)."""
    xyz = np.array(ratbody.read_keypoints(dannce_part, up="+z").xyz, dtype=np.float64)
    took = []

    def work():
        start = time.perf_counter()
        ref_model.predict(xyz)
        took.append(time.perf_counter() - start)

    t = threading.Thread(target=work)
    last = time.perf_counter()
    longest_pause = 0.0
    t.start()
    while t.is_alive():
        now = time.perf_counter()
        longest_pause, last = max(longest_pause, now - last), now
    t.join()
    assert took[0] > 0.1, took  # long enough to tell
    assert longest_pause < 0.5 * took[0], (longest_pause, took)  # held, it would be about the whole of took


def test_devices_lists_the_vulkan_device_the_model_runs_on(vk_model, ref_model, model_path):
    assert vk_model.device in ratbody.devices()
    assert vk_model.backend == "vk" and ref_model.backend == "ref" and ref_model.device == "cpu"
    by_index = ratbody.Model(model_path, backend="vk", device="0")
    assert by_index.device == ratbody.devices()[0]


def test_an_ensemble_equals_the_cli_ensemble_and_one_model_twice_has_spread_0(model_path, no_eyes_model_path, dannce,
                                                                             cli, tmp_path):
    """Model([a, b]) is `ratbody predict --model a,b`: the mean of the members' points and each point's spread, bit
    for bit. One file twice is two members that agree: the single model's points and spread 0. Members with other
    keypoints are refused, naming the file."""
    path = part_of(dannce, 12, tmp_path / "dannce_12.csv")
    code, out = cli("predict", "--model", f"{model_path},{model_path}", "--keypoints", path, "--backend", "ref",
                    "--up", "+z", "--out", tmp_path / "cli")
    assert code == 0, out
    kp = ratbody.read_keypoints(path, up="+z")
    ensemble = ratbody.Model([model_path, model_path], backend="ref")
    assert ensemble.paths == [str(model_path), str(model_path)]
    pred = ensemble.predict(kp)
    single = ratbody.Model(model_path, backend="ref").predict(kp)
    assert single.spread is None
    assert pred.spread.shape == (len(kp), len(ensemble.point_names))
    np.testing.assert_array_equal(pred.points, single.points)
    ok = pred.predicted
    assert ok.sum() > len(kp) // 2
    assert (pred.spread[ok] == 0).all() and np.isnan(pred.spread[~ok]).all()
    points, spread = read_surface_csv_spread(tmp_path / "cli" / "surface.csv", pred.point_names)
    assert sorted(points) == [int(f) for f, p in zip(pred.frames, ok) if p]
    for i, f in enumerate(pred.frames):
        if ok[i]:
            np.testing.assert_array_equal(pred.points[i], points[int(f)])
            np.testing.assert_array_equal(pred.spread[i], spread[int(f)])
    with pytest.raises(ratbody.InputError, match=re.escape(str(no_eyes_model_path)) + " has other keypoints or points"):
        ratbody.Model([model_path, no_eyes_model_path], backend="ref")

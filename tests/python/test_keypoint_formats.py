"""read_keypoints reads every format the CLI reads: the shipped DANNCE and sleap-anipose fixtures, Anipose and
DeepLabCut CSV written here with known values, and a ratbody dataset; units and up axis as the CLI takes them."""
import csv

import numpy as np
import pytest

import ratbody
from keypoint_files import write_anipose_csv, write_dlc_csv

MODEL_KEYPOINTS = ["nose", "eye_left", "eye_right", "ear_left", "ear_right", "paw_front_left", "paw_front_right",
                   "paw_back_left", "paw_back_right", "tail_base"]
# anipose_dlc_rat_example.json's names for them, and one more part the model does not use.
RAT_PARTS = ["snout", "left_eye", "right_eye", "left_ear", "right_ear", "left_forepaw", "right_forepaw", "left_hindpaw",
             "right_hindpaw", "tailbase", "spine_mid"]


def standing_rat(frames):
    """frames x 11 x 3 mm: head forward along +x, paws on the floor (z 0..3), walking a little each frame."""
    base = np.array([[100, 0, 40], [85, 10, 50], [85, -10, 50], [70, 15, 55], [70, -15, 55], [60, 20, 2], [55, -20, 0],
                     [-30, 25, 1], [-35, -25, 3], [-70, 0, 30], [0, 0, 60]], dtype=np.float64)
    return np.stack([base + f * np.array([6.5, 2.25, 0.0]) for f in range(frames)]).astype(np.float32)


@pytest.fixture(scope="module")
def rat_map(source_dir):
    return source_dir / "assets" / "maps" / "anipose_dlc_rat_example.json"


def test_dannce_fixture(dannce_file, dannce_map):
    kp = ratbody.read_keypoints(dannce_file, map=dannce_map)
    assert (kp.source_format, kp.source_units, kp.source_up) == ("dannce", "mm", "+z")
    assert kp.names == MODEL_KEYPOINTS
    assert kp.xyz.shape == (len(kp), 10, 3) and kp.xyz.dtype == np.float32 and kp.frames.shape == (len(kp),)
    assert len(kp) == 1000
    np.testing.assert_array_equal(kp.frames, 1 + 10 * np.arange(1000))  # its sampleID: every 10th frame from 1
    # mouse22 has no eyes: missing (NaN) in every frame; the other keypoints are there in most frames.
    assert np.isnan(kp.xyz[:, 1:3]).all() and not kp.observed[:, 1:3].any()
    np.testing.assert_array_equal(kp.observed, ~np.isnan(kp.xyz).any(axis=2))
    assert kp.observed[:, [0, 3, 4, 5, 6, 7, 8, 9]].mean() > 0.9
    assert not kp.xyz.flags.writeable


def test_sleap_anipose_fixture_its_up_axis_and_its_tracks(fixtures_dir, source_dir):
    path = fixtures_dir / "sleap_anipose" / "mouse_points3d.h5"
    smap = source_dir / "assets" / "maps" / "sleap_mouse34.json"
    with pytest.raises(ratbody.InputError, match=r"mouse_points3d.h5: \+z is not up.*up looks like -y"):
        ratbody.read_keypoints(path, map=smap)  # the file is -y up, and the automatic check says so
    kp = ratbody.read_keypoints(path, map=smap, up="-y")
    assert (kp.source_format, kp.source_up) == ("sleap", "-y") and kp.names == MODEL_KEYPOINTS
    assert len(kp) == 3600
    assert kp.observed.any(axis=0).sum() >= 8
    paws, head = kp.xyz[:, 5:9, 2], kp.xyz[:, [0, 3, 4], 2]
    assert np.nanmedian(paws) < np.nanmedian(head)  # rotated: the paws are below the head
    with pytest.raises(ratbody.InputError, match="track"):
        ratbody.read_keypoints(path, map=smap, up="-y", track=99)


def test_anipose_csv_values_scores_and_missing_points(tmp_path, rat_map):
    xyz = standing_rat(6)
    xyz[1, 1] = np.nan  # frame 1: no left eye
    scores = [[0.9] * len(RAT_PARTS) for _ in range(6)]
    scores[2][4] = 0.1  # frame 2: the right ear scored low
    path = tmp_path / "pose3d.csv"
    write_anipose_csv(path, RAT_PARTS, xyz, scores, fnum=range(10, 16))
    kp = ratbody.read_keypoints(path, map=rat_map)
    assert kp.source_format == "anipose"
    np.testing.assert_array_equal(kp.frames, np.arange(10, 16))
    np.testing.assert_array_equal(kp.xyz, xyz[:, :10])  # spine_mid is not a model keypoint
    assert not kp.observed[1, 1] and kp.observed[2, 4]
    low = ratbody.read_keypoints(path, map=rat_map, min_score=0.5)
    assert not low.observed[2, 4] and np.isnan(low.xyz[2, 4]).all()
    assert low.observed.sum() == kp.observed.sum() - 1


def test_units_are_checked_or_converted(tmp_path, rat_map):
    xyz = standing_rat(6)
    path = tmp_path / "pose3d_m.csv"
    write_anipose_csv(path, RAT_PARTS, xyz / 1000)
    with pytest.raises(ratbody.InputError, match="pose3d_m.csv"):
        ratbody.read_keypoints(path, map=rat_map)  # looks like metres, and says so
    kp = ratbody.read_keypoints(path, map=rat_map, units="m")
    assert kp.source_units == "m"
    np.testing.assert_allclose(kp.xyz, xyz[:, :10], rtol=1e-6, atol=1e-4)


def test_the_up_axis_is_rotated_onto_plus_z(tmp_path, rat_map):
    xyz = standing_rat(6)
    y_up = xyz[:, :, [0, 2, 1]] * np.array([1, 1, -1], dtype=np.float32)  # (x, z, -y): a right-handed +y-up file
    path = tmp_path / "pose3d_yup.csv"
    write_anipose_csv(path, RAT_PARTS, y_up)
    with pytest.raises(ratbody.InputError, match="up"):
        ratbody.read_keypoints(path, map=rat_map)
    kp = ratbody.read_keypoints(path, map=rat_map, up="+y")
    assert kp.source_up == "+y"
    assert kp.xyz[:, 5:9, 2].max() < kp.xyz[:, 0, 2].min()  # paws below the nose: +z is up
    # A proper rotation: distances between keypoints are kept.
    d = lambda a: np.linalg.norm(a[:, :, None] - a[:, None, :], axis=3)
    np.testing.assert_allclose(d(kp.xyz), d(xyz[:, :10]), atol=1e-3)


def test_deeplabcut_csv(tmp_path, rat_map):
    xyz = standing_rat(5)
    xyz[1, 1] = np.nan
    path = tmp_path / "dlc3d.csv"
    write_dlc_csv(path, RAT_PARTS, xyz)
    kp = ratbody.read_keypoints(path, map=rat_map)
    assert kp.source_format == "dlc"
    np.testing.assert_array_equal(kp.frames, np.arange(5))
    np.testing.assert_array_equal(kp.xyz, xyz[:, :10])
    assert kp.observed.sum() == 5 * 10 - 1


def test_a_ratbody_dataset(dataset_dir):
    """The simulated dataset the test model was trained on: one session's keypoints as its keypoints.csv holds them."""
    with pytest.raises(ratbody.InputError, match="several sessions .*choose one"):
        ratbody.read_keypoints(dataset_dir)
    with open(dataset_dir / "keypoints.csv") as f:
        rows = [r for r in csv.DictReader(f)]
    session = rows[0]["session"]
    kp = ratbody.read_keypoints(dataset_dir, session=session)
    assert kp.source_format == "ratbody" and kp.names == MODEL_KEYPOINTS
    mine = [r for r in rows if r["session"] == session]
    frames = sorted({int(r["frame"]) for r in mine})
    np.testing.assert_array_equal(kp.frames, frames)
    expected = np.full((len(frames), 10, 3), np.nan, dtype=np.float32)
    for r in mine:
        expected[frames.index(int(r["frame"])), MODEL_KEYPOINTS.index(r["keypoint"])] = [r["x"], r["y"], r["z"]]
    np.testing.assert_array_equal(kp.xyz, expected)
    assert kp.observed.mean() > 0.5

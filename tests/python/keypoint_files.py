"""Writing the keypoint files labs bring (Anipose and DeepLabCut CSV), for the tests to read back."""
import csv

import numpy as np


def _field(v):
    return "" if np.isnan(v) else repr(float(v))  # a float32's shortest decimal reads back to the same float32


def write_anipose_csv(path, names, xyz, scores=None, fnum=None):
    """Anipose's pose-3d CSV: per part x, y, z, error, ncams, score; NaN coordinates as empty fields.
    xyz: frames x parts x 3; scores: frames x parts (default 0.9, 0 where missing); fnum: frame numbers (0, 1, ...)."""
    frames = len(xyz)
    fnum = range(frames) if fnum is None else fnum
    header = [f"{p}_{c}" for p in names for c in ("x", "y", "z", "error", "ncams", "score")]
    header += [f"M_{i}{j}" for i in range(3) for j in range(3)] + ["center_0", "center_1", "center_2", "fnum"]
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        for i in range(frames):
            row = []
            for k in range(len(names)):
                missing = np.isnan(xyz[i][k]).any()
                score = 0.0 if missing else (0.9 if scores is None else scores[i][k])
                row += [_field(v) for v in xyz[i][k]] + ["1.25", "3", repr(score)]
            w.writerow(row + ["1", "0", "0", "0", "1", "0", "0", "0", "1", "0", "0", "0", str(int(fnum[i]))])


def write_dlc_csv(path, names, xyz):
    """DeepLabCut's 3D CSV (scorer / bodyparts / coords header rows, then the frame index and x, y, z per part)."""
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["scorer"] + ["DLC_3D"] * (3 * len(names)))
        w.writerow(["bodyparts"] + [p for p in names for _ in range(3)])
        w.writerow(["coords"] + ["x", "y", "z"] * len(names))
        for i, frame in enumerate(xyz):
            w.writerow([str(i)] + [_field(v) for v in np.asarray(frame).reshape(-1)])

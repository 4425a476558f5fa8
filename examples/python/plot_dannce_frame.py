"""A DANNCE recording's frame as ratbody sees it: keypoints, predicted surface points and the dense surface.

Run it as a script or cell by cell (# %%) in an editor that knows notebook cells:

    PYTHONPATH=build/python python3 examples/python/plot_dannce_frame.py --model model.safetensors --out frame.png

It reads the DANNCE fixture shipped beside the checkout (../shared/fixtures/dannce/save_data_AVG.mat, a mouse:
DANNCE's mouse22 skeleton) through the map assets/maps/dannce_mouse22.json, predicts the frames around the one it
draws (--window; the whole surface costs tens of milliseconds a frame), and draws that frame from two sides into a PNG.
"""
# %% Inputs
import argparse
import os
import pathlib
import tempfile

import matplotlib

matplotlib.use("Agg")  # files only, no window
import matplotlib.pyplot as plt
import numpy as np

import ratbody

checkout = pathlib.Path(__file__).resolve().parents[2]
parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--model", required=True, help="a trained model (.safetensors, from `ratbody train`)")
parser.add_argument("--keypoints", default=checkout.parent / "shared" / "fixtures" / "dannce" / "save_data_AVG.mat")
parser.add_argument("--map", default=checkout / "assets" / "maps" / "dannce_mouse22.json")
parser.add_argument("--frame", type=int, default=None, help="frame number to draw (default: the file's middle frame)")
parser.add_argument("--window", type=int, default=30,
                    help="frames predicted around it (a rat new to the model has its size read off these frames)")
parser.add_argument("--backend", default="vk", choices=["vk", "ref"])
parser.add_argument("--out", default="dannce_frame.png", help="the PNG to write")
args = parser.parse_args()

# %% Read the keypoints: frames x 10 x 3, mm, +z up (the map names which DANNCE joint is which model keypoint)
keypoints = ratbody.read_keypoints(args.keypoints, map=args.map)
print(keypoints)

# %% Choose the frame and the window of frames around it
frames = list(keypoints.frames)
if args.frame is None:
    args.frame = frames[len(frames) // 2]
if args.frame not in frames:
    raise SystemExit(f"frame {args.frame} is not in {args.keypoints} (frames {frames[0]}..{frames[-1]})")
centre = frames.index(args.frame)
begin = max(0, centre - args.window // 2)
window = slice(begin, min(len(frames), begin + max(1, args.window)))

# %% Predict the window: surface points, and the whole surface of each frame
model = ratbody.Model(args.model, backend=args.backend)
print(model)
prediction = model.predict(keypoints.xyz[window], frames=frames[window], meshes=True)
print(f"frames {frames[window][0]}..{frames[window][-1]}: {int(prediction.predicted.sum())} of {len(prediction)} predicted"
      f"{' (a rat new to the model: its size read off their keypoints)' if prediction.new_rat else ''}")
i = centre - begin
if not prediction.predicted[i]:
    raise SystemExit(f"frame {args.frame} could not be predicted (too few keypoints)")
kp, points = keypoints.xyz[centre], prediction.points[i]
vertices, faces = prediction.vertices[i], prediction.faces

# %% Draw it from the side and from above: the surface, its predicted points, the file's keypoints
fig = plt.figure(figsize=(11, 5.5))
for n, (elevation, azimuth, title) in enumerate([(15, -60, "the side"), (88, -90, "above")]):
    ax = fig.add_subplot(1, 2, n + 1, projection="3d")
    ax.plot_trisurf(vertices[:, 0], vertices[:, 1], vertices[:, 2], triangles=faces, color="tan", alpha=0.35,
                    linewidth=0)
    ax.scatter(*points.T, s=4, c="tab:blue", label=f"{points.shape[0]} predicted surface points")
    seen = ~np.isnan(kp).any(axis=1)
    ax.scatter(*kp[seen].T, s=40, c="tab:red", depthshade=False, label="keypoints (DANNCE)")
    for name, p in zip(keypoints.names, kp):
        if not np.isnan(p).any():
            ax.text(*p, " " + name, fontsize=6)
    lo, hi = vertices.min(axis=0), vertices.max(axis=0)
    half = (hi - lo).max() / 2
    mid = (hi + lo) / 2
    ax.set(xlim=(mid[0] - half, mid[0] + half), ylim=(mid[1] - half, mid[1] + half), zlim=(mid[2] - half, mid[2] + half),
           xlabel="x (mm)", ylabel="y (mm)", zlabel="z (mm)", title=f"from {title}")
    ax.view_init(elevation, azimuth)
    if n == 0:
        ax.legend(loc="upper left", fontsize=7)
fig.suptitle(f"{pathlib.Path(args.keypoints).name}, frame {args.frame}: {model.num_vertices}-vertex surface "
             f"({args.backend} backend)")
fig.tight_layout()

# %% Write the PNG whole or not at all: a temporary beside it, renamed when complete
out = pathlib.Path(args.out)
out.parent.mkdir(parents=True, exist_ok=True)
with tempfile.NamedTemporaryFile(dir=out.parent, prefix=out.name + ".", suffix=".tmp", delete=False) as tmp:
    try:
        fig.savefig(tmp, format="png", dpi=110)
        tmp.close()
        os.replace(tmp.name, out)
    except BaseException:
        os.unlink(tmp.name)
        raise
print(f"wrote {out} (frame {args.frame})")

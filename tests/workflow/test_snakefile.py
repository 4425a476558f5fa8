"""workflows/Snakefile run with `--cores 2` on the shared fixtures (issue 19 item 5).

Two sessions (the DANNCE .mat with a camera and a video, the sleap-anipose .h5 with its own map and --up) go to
predictions and an overlay; and a sharded run killed (with its ratbody jobs) once a session is complete, then
restarted, ends with the same bytes under predictions/ as an uninterrupted one, its restart skipping the complete
session. RATBODY_CLI is the built tool; the shipped model predicts.
"""
import json
import os
import shutil
import signal
import struct
import subprocess
import time
import zlib
from pathlib import Path

import pytest

SOURCE = Path(__file__).resolve().parents[2]
SNAKEFILE = SOURCE / "workflows" / "Snakefile"
FIXTURES = Path(os.environ.get("RATBODY_SHARED_DIR", SOURCE.parent / "shared")) / "fixtures"
BUILT = os.environ.get("RATBODY_CLI", str(SOURCE / "build" / "ratbody"))
RATBODY = BUILT  # a copy made at the start (ratbody_copy): one binary for every run the bytes are compared between
DANNCE = FIXTURES / "dannce" / "save_data_AVG.mat"
SLEAP = FIXTURES / "sleap_anipose" / "mouse_points3d.h5"
# The camera of the DANNCE session: 1 m above the fixture's rat (near x 80, y 28 mm), looking straight down.
WIDTH, HEIGHT, FOCAL = 160, 120, 100.0
CENTRE = (80.0, 28.0, 1000.0)
GREY = 90


def png(path, width, height, rgb_rows):
    raw = b"".join(b"\x00" + bytes(row) for row in rgb_rows)
    chunk = lambda kind, data: struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))
    path.write_bytes(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)) +
                     chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))


def read_png(path):
    """8-bit RGB or RGBA PNG (any filter) -> (width, height, rows of bytes, channels)."""
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", path
    pos, idat = 8, b""
    while pos < len(data):
        (n,), kind = struct.unpack(">I", data[pos:pos + 4]), data[pos + 4:pos + 8]
        body = data[pos + 8:pos + 8 + n]
        if kind == b"IHDR":
            w, h, depth, colour = struct.unpack(">IIBB", body[:10])
            assert depth == 8 and colour in (2, 6), f"{path}: depth {depth}, colour type {colour}"
            ch = 3 if colour == 2 else 4
        elif kind == b"IDAT":
            idat += body
        pos += 12 + n
    raw, stride, rows, prev = zlib.decompress(idat), w * ch, [], bytearray(w * ch)
    for y in range(h):
        f, line = raw[y * (stride + 1)], bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - ch] if i >= ch else 0
            b, c = prev[i], prev[i - ch] if i >= ch else 0
            if f == 1:
                line[i] = (line[i] + a) & 255
            elif f == 2:
                line[i] = (line[i] + b) & 255
            elif f == 3:
                line[i] = (line[i] + (a + b) // 2) & 255
            elif f == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        rows.append(bytes(line))
        prev = line
    return w, h, rows, ch


def dannce_session(folder, camera):
    folder.mkdir(parents=True)
    (folder / DANNCE.name).symlink_to(DANNCE)
    if not camera:
        return
    # Anipose calibration: x_cam = R x + t, R = diag(1, -1, -1) (Rodrigues (pi, 0, 0)), t = -R * centre.
    cx, cy, cz = CENTRE
    (folder / "calibration.toml").write_text(
        f'[cam_0]\nname = "top"\nsize = [ {WIDTH}, {HEIGHT},]\n'
        f"matrix = [ [ {FOCAL}, 0.0, {(WIDTH - 1) / 2},], [ 0.0, {FOCAL}, {(HEIGHT - 1) / 2},], [ 0.0, 0.0, 1.0,],]\n"
        f"distortions = [ 0.0, 0.0, 0.0, 0.0, 0.0,]\nrotation = [ 3.141592653589793, 0.0, 0.0,]\n"
        f"translation = [ {-cx}, {cy}, {cz},]\n")
    frames = folder / "videos" / "top"
    frames.mkdir(parents=True)
    # A video as long as the file (it numbers frames 1, 11, ..., 9991): one grey picture, linked under every name.
    png(frames / "000000.png", WIDTH, HEIGHT, [[GREY] * (3 * WIDTH)] * HEIGHT)
    for f in range(1, 9992):
        os.link(frames / "000000.png", frames / f"{f:06d}.png")


DANNCE_MAP = SOURCE / "assets" / "maps" / "dannce_mouse22.json"


def config(tmp, sessions, out, **extra):
    lines = [f"sessions: {sessions}", f"out: {out}", f"ratbody: {RATBODY}", f"map: {DANNCE_MAP}"]
    lines += [f"{k}: {v!r}" if isinstance(v, str) else f"{k}: {v}" for k, v in extra.items()]
    path = tmp / f"config_{out.name}.yaml"
    path.write_text("\n".join(lines) + "\n")
    return path


def snakemake(cfg, cwd, *more):
    return ["snakemake", "-s", str(SNAKEFILE), "--configfile", str(cfg), "--cores", "2", *more]


def run(cfg, cwd, *more):
    r = subprocess.run(snakemake(cfg, cwd, *more), cwd=cwd, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    return r


def files_under(root):
    return {str(p.relative_to(root)): p.read_bytes() for p in sorted(Path(root).rglob("*")) if p.is_file()}


@pytest.fixture(scope="session", autouse=True)
def ratbody_copy(tmp_path_factory):
    global RATBODY
    RATBODY = str(tmp_path_factory.mktemp("bin") / "ratbody")
    shutil.copy2(BUILT, RATBODY)


@pytest.fixture(autouse=True)
def validation(monkeypatch):
    monkeypatch.setenv("RATBODY_VALIDATION", "1")
    monkeypatch.setenv("LP_NUM_THREADS", "2")


def test_two_sessions_to_predictions_and_an_overlay(tmp_path):
    sessions = tmp_path / "sessions"
    dannce_session(sessions / "dannce_rat", camera=True)
    mouse = sessions / "sleap_mouse"
    mouse.mkdir()
    (mouse / SLEAP.name).symlink_to(SLEAP)
    (mouse / "map.json").symlink_to(SOURCE / "assets" / "maps" / "sleap_mouse34.json")
    (mouse / "predict_options.txt").write_text("--up -y  # the file is -y up\n")
    out = tmp_path / "out"
    run(config(tmp_path, sessions, out, frames="0:12", predict_options="--backend ref"), tmp_path)

    for name, frames, source in (("dannce_rat", [1, 11], DANNCE), ("sleap_mouse", list(range(12)), SLEAP)):
        d = out / "predictions" / name
        j = json.loads((d / "surface.json").read_text())
        assert j["keypoints"]["file"] == str(sessions / name / source.name), j["keypoints"]["file"]
        assert j["frames"]["predicted"] == len(frames) and j["request"]["frames"] == "0:12"
        rows = (d / "surface.csv").read_text().splitlines()
        assert sorted({int(r.split(",")[0]) for r in rows[1:]}) == frames
        assert sorted(p.name for p in (d / "meshes").iterdir()) == [f"mesh_{f:06d}.ply" for f in frames]
        assert not list((out / "predictions").glob("*.partial"))
        log = (out / "logs" / f"predict_{name}.log").read_text()
        assert "Vulkan validation" not in log, log
    assert json.loads((out / "predictions" / "sleap_mouse" / "surface.json").read_text())["keypoints"]["up_axis"]["read"] == "-y"
    for name, map_path in (("dannce_rat", SOURCE / "assets" / "maps" / "dannce_mouse22.json"), ("sleap_mouse", mouse / "map.json")):
        assert json.loads((out / "predictions" / name / "surface.json").read_text())["keypoints"]["map"] == str(map_path)

    # The overlay: only the session with a camera has one; its stills show the surface where the camera sees the rat.
    assert sorted(p.name for p in (out / "overlays").iterdir()) == ["dannce_rat"]
    overlay = out / "overlays" / "dannce_rat"
    assert (overlay / "top.mp4").stat().st_size > 0
    stills = sorted(overlay.glob("top_*.png"))
    assert stills, sorted(p.name for p in overlay.iterdir())
    w, h, rows, ch = read_png(stills[0])
    assert (w, h) == (WIDTH, HEIGHT)
    drawn = sum(1 for row in rows for x in range(w) if any(abs(row[ch * x + c] - GREY) > 20 for c in range(3)))
    assert 0.002 * w * h < drawn < 0.5 * w * h, drawn

    # Run again: nothing to do.
    again = run(config(tmp_path, sessions, out, frames="0:12", predict_options="--backend ref"), tmp_path, "--dry-run")
    assert "Nothing to be done" in again.stdout + again.stderr


def test_killed_sharded_run_ends_with_the_bytes_of_an_uninterrupted_one(tmp_path):
    # Three DANNCE sessions in 2 shards: shard 0 predicts a then c, shard 1 b.
    sessions = tmp_path / "sessions"
    for name in ("a", "b", "c"):
        folder = sessions / name
        folder.mkdir(parents=True)
        (folder / DANNCE.name).write_bytes(DANNCE.read_bytes())  # copies: one file cannot be two sessions
    out = tmp_path / "out"
    cfg = config(tmp_path, sessions, out, frames="0:40", shards=2)
    whole = run(cfg, tmp_path)
    reference = files_under(out / "predictions")
    assert {k.split("/")[0] for k in reference} == {"a", "b", "c"}, sorted(reference)
    assert "shard 0/2" in (out / "logs" / "predict_shard_0-of-2.log").read_text()
    # The Slurm example runs the same command: its two tasks, given the workflow's list, write the same bytes.
    slurm = tmp_path / "slurm"
    env = dict(os.environ, PATH=f"{Path(RATBODY).parent}:{os.environ['PATH']}")
    for task in ("0", "1"):
        r = subprocess.run(["bash", str(SOURCE / "examples" / "slurm" / "predict_array.sh"), str(out / "lists" / "sessions.txt"),
                            "shipped", str(slurm), "2", str(DANNCE_MAP), "--frames", "0:40"], env=dict(env, SLURM_ARRAY_TASK_ID=task),
                           capture_output=True, text=True, timeout=300)
        assert r.returncode == 0, r.stdout + r.stderr
    slurm_files = files_under(slurm)
    assert slurm_files.keys() == reference.keys()
    differ = [rel for rel in reference if slurm_files[rel] != reference[rel]]
    assert differ == [], differ
    subprocess.run(["rm", "-rf", str(out), str(slurm), str(tmp_path / ".snakemake")], check=True)

    # Killed (snakemake and its ratbody jobs, SIGKILL) once session a is complete and before c is.
    p = subprocess.Popen(snakemake(cfg, tmp_path), cwd=tmp_path, start_new_session=True,
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    t0 = time.time()
    while not (out / "predictions" / "a" / "surface.json").exists():
        assert p.poll() is None and time.time() - t0 < 240, "the run ended before session a was complete"
        time.sleep(0.005)
    os.killpg(p.pid, signal.SIGKILL)
    p.wait()
    assert not (out / "predictions" / "c" / "surface.json").exists(), "session c was complete before the kill"
    # What the kill left under final names is the uninterrupted run's.
    for rel, data in files_under(out / "predictions").items():
        if ".partial" not in rel:
            assert reference.get(rel) == data, rel

    run(cfg, tmp_path, "--unlock")
    run(cfg, tmp_path, "--rerun-incomplete")
    assert files_under(out / "predictions") == reference
    log = (out / "logs" / "predict_shard_0-of-2.log").read_text()
    assert "1 to predict, 1 already complete (skipped)" in log, log

"""Reading the files `ratbody predict` writes, independently of the library (the tests compare them with Python's
predictions)."""
import pathlib

import numpy as np


def read_surface_csv(path, point_names):
    """surface.csv (frame,point,x,y,z: one row per valid point, shortest round-trip decimals) as
    {frame: N x 3 float32}, points in the order of point_names."""
    index = {name: j for j, name in enumerate(point_names)}
    frames = {}
    with open(path) as f:
        assert f.readline().strip() == "frame,point,x,y,z"
        for line in f:
            frame, point, x, y, z = line.rstrip("\n").split(",")
            rows = frames.setdefault(int(frame), np.full((len(point_names), 3), np.nan, dtype=np.float32))
            rows[index[point]] = np.array([x, y, z], dtype=np.float32)
    return frames


def read_surface_csv_spread(path, point_names):
    """An ensemble's surface.csv (frame,point,x,y,z,spread_mm) as ({frame: N x 3 float32}, {frame: N float32})."""
    index = {name: j for j, name in enumerate(point_names)}
    frames, spread = {}, {}
    with open(path) as f:
        assert f.readline().strip() == "frame,point,x,y,z,spread_mm"
        for line in f:
            frame, point, x, y, z, s = line.rstrip("\n").split(",")
            rows = frames.setdefault(int(frame), np.full((len(point_names), 3), np.nan, dtype=np.float32))
            rows[index[point]] = np.array([x, y, z], dtype=np.float32)
            spread.setdefault(int(frame), np.full(len(point_names), np.nan, dtype=np.float32))[index[point]] = np.float32(s)
    return frames, spread


def read_ply_vertices(path):
    """The vertices of a binary little-endian PLY whose vertices are three doubles (as geom::write_ply writes)."""
    data = pathlib.Path(path).read_bytes()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    header = data[:end].decode().splitlines()
    assert "format binary_little_endian 1.0" in header, header
    vertices = next(int(line.split()[2]) for line in header if line.startswith("element vertex"))
    assert [line for line in header if line.startswith("property") and "vertex_indices" not in line] == [
        "property double x", "property double y", "property double z"], header
    return np.frombuffer(data, dtype="<f8", count=vertices * 3, offset=end).reshape(vertices, 3)

"""ratbody from Python: dense rat body surfaces from sparse 3D keypoints.

    import ratbody
    kp = ratbody.read_keypoints("save_data_AVG.mat", map="assets/maps/dannce_mouse22.json")
    model = ratbody.Model("model.safetensors", backend="vk")      # or backend="ref" (CPU references)
    pred = model.predict(kp, meshes=True)
    pred.points      # frames x N x 3 (mm), NaN where a frame could not be predicted
    pred.vertices    # frames x V x 3, pred.faces M x 3: one whole surface per frame

The same library steps as `ratbody predict`; errors are ratbody.InputError (a ValueError) and ratbody.GpuError
(a RuntimeError) with the library's messages.
"""
from ._ratbody import (GpuError, InputError, Keypoints, Model, Prediction, __version__, devices,
                       read_keypoints)

__all__ = ["GpuError", "InputError", "Keypoints", "Model", "Prediction", "__version__", "devices", "read_keypoints"]

"""A pinhole camera in numpy: where world points fall in a rendered frame (the renderer's independent check)."""

import numpy as np


def project(model, data, points: np.ndarray, width: int, height: int, camera: str = "side") -> np.ndarray:
    """Pixel coordinates (column, row) of world points seen through ``camera``.

    Args:
        model, data: MuJoCo model and data (after mj_forward).
        points: World points, shape (N, 3) [m].
        width, height: Frame size [px].

    Returns:
        (N, 2) array of (column, row) [px], row 0 at the top.
    """
    import mujoco  # on use: mujoco must not load before the renderer has chosen MUJOCO_GL

    cid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera)
    pos = data.cam_xpos[cid]
    mat = data.cam_xmat[cid].reshape(3, 3)  # columns: camera x (right), y (up), z (backwards)
    rel = (np.asarray(points, dtype=float) - pos) @ mat
    f = 0.5 * height / np.tan(np.deg2rad(model.cam_fovy[cid]) / 2)
    col = width / 2 + f * rel[:, 0] / -rel[:, 2]
    row = height / 2 - f * rel[:, 1] / -rel[:, 2]
    return np.stack([col, row], axis=1)

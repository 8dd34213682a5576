"""Videos read back with imageio-ffmpeg's ffmpeg binary run directly (not through mediapy, which wrote them;
``mediapy.read_video`` does not work with ffmpeg 9): the renderer's independent check of what it wrote."""

import re
import subprocess
from pathlib import Path

import numpy as np


def decode_video(path, max_frames: int | None = None) -> np.ndarray:
    """Decode a video to an (N, height, width, 3) uint8 array."""
    import imageio_ffmpeg

    path, exe = Path(path), imageio_ffmpeg.get_ffmpeg_exe()
    assert path.is_file(), f"video '{path}' does not exist"
    info = subprocess.run([exe, "-hide_banner", "-i", str(path)], capture_output=True, text=True)
    match = re.search(r"Stream #.*?Video: .*?(\d{2,5})x(\d{2,5})", info.stderr)
    assert match, f"'{path}' has no video stream"
    width, height = int(match.group(1)), int(match.group(2))
    cmd = [exe, "-v", "error", "-i", str(path)]
    if max_frames is not None:
        cmd += ["-frames:v", str(int(max_frames))]
    proc = subprocess.run([*cmd, "-f", "rawvideo", "-pix_fmt", "rgb24", "-"], capture_output=True, check=True)
    assert len(proc.stdout) % (width * height * 3) == 0, f"'{path}': not a whole number of {width}x{height} frames"
    return np.frombuffer(proc.stdout, dtype=np.uint8).reshape(-1, height, width, 3)


def probe_video(path) -> tuple[int, int, int]:
    """(frame count, width, height) of a video."""
    frames = decode_video(path)
    return frames.shape[0], frames.shape[2], frames.shape[1]

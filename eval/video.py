"""Write rendered evaluation episodes as MP4 (imageio-ffmpeg) or, without ffmpeg, GIF."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from run_tools.errors import UsageError


def ffmpeg_available() -> bool:
    try:
        import imageio_ffmpeg

        imageio_ffmpeg.get_ffmpeg_exe()
    except (ImportError, RuntimeError):
        return False
    return True


def write_video(frames: Sequence[np.ndarray], path_stem: Path, fps: float) -> Path:
    """Write ``frames`` (H x W x 3 uint8) to ``<stem>.mp4`` (or ``.gif``); return the path.

    Also saves the middle frame as ``<stem>_frame.png`` (a still for READMEs).
    """
    import imageio.v2 as iio

    frames = [np.asarray(f) for f in frames if f is not None]
    if not frames:
        raise UsageError("no frames to write (did the env render? use render_mode='rgb_array')")
    if frames[0].ndim != 3 or frames[0].shape[2] not in (3, 4):
        raise UsageError(f"frames must be H x W x 3 images, got shape {frames[0].shape}")
    frames = [f[..., :3].astype(np.uint8, copy=False) for f in frames]
    path_stem.parent.mkdir(parents=True, exist_ok=True)
    iio.imwrite(path_stem.with_name(path_stem.name + "_frame.png"), frames[len(frames) // 2])
    if ffmpeg_available():
        path = path_stem.with_suffix(".mp4")
        iio.mimwrite(path, frames, fps=fps, macro_block_size=1)
    else:
        path = path_stem.with_suffix(".gif")
        iio.mimwrite(path, frames, duration=1000.0 / fps, loop=0)
    return path

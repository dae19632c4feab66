"""A streaming MP4 writer for ``kac-bench play --video``: frames go to the file as they come.

Each frame is encoded (H.264, ``yuv420p``, the format every player reads)
by PyAV, the ``video`` extra, and written at once, so memory holds one
frame and the encoder's look-ahead whatever the episode's length (Gymnasium's
``RecordVideo`` keeps every frame of an episode in memory until it ends).

The file is written through :func:`kac_gym.atomic_write.atomic_open`: a
failed write (a full disk, a removed folder) raises ``OSError`` and leaves
no partial file, and a finished video replaces ``path`` in one rename, so
``path`` is either a whole, playable MP4 or what it was before.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator

import numpy as np

from kac_gym.atomic_write import atomic_open

#: x264 settings: "veryfast" encodes a 600 x 400 frame in a few milliseconds; crf 23 is x264's
#: default quality
ENCODER_OPTIONS = {"preset": "veryfast", "crf": "23"}


def _even(frame: np.ndarray) -> np.ndarray:
    """``frame`` padded (edge pixels) to an even height and width, as ``yuv420p`` needs."""
    pad_h, pad_w = frame.shape[0] % 2, frame.shape[1] % 2
    if pad_h or pad_w:
        frame = np.pad(frame, ((0, pad_h), (0, pad_w), (0, 0)), mode="edge")
    return frame


@contextlib.contextmanager
def mp4_writer(path, fps: int) -> Iterator[Callable[[np.ndarray], None]]:
    """Open ``path`` for an MP4 at ``fps`` frames per second; yield ``write(frame)``.

    ``frame`` is an ``(height, width, 3)`` uint8 RGB array (a Gymnasium
    ``rgb_array`` render); every frame has the first one's size. On leaving
    the block normally the encoder is flushed and the file put in place; on
    any exception (including an ``OSError`` of a write) the partial file is
    removed and the exception propagates.
    """
    import av

    with atomic_open(path, "wb") as fh:
        container = av.open(fh, mode="w", format="mp4")
        stream = None
        try:

            def write(frame: np.ndarray) -> None:
                nonlocal stream
                frame = _even(np.asarray(frame, dtype=np.uint8))
                if stream is None:
                    stream = container.add_stream("libx264", rate=fps, options=ENCODER_OPTIONS)
                    stream.height, stream.width = frame.shape[:2]
                    stream.pix_fmt = "yuv420p"
                container.mux(stream.encode(av.VideoFrame.from_ndarray(frame, format="rgb24")))

            yield write
            if stream is not None:
                container.mux(stream.encode())  # flush the encoder's delayed frames
        except BaseException:
            with contextlib.suppress(Exception):  # the trailer's write may fail again
                container.close()
            raise
        container.close()  # writes the index (moov atom); a failed write raises here

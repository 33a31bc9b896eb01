"""Frame normalisation: whatever a camera, a video or an image file gives -> RGB uint8.

Grayscale (``(h, w)`` or ``(h, w, 1)``), BGR or RGB, BGRA or RGBA, 8- or 16-bit
and float images in [0, 1] are accepted; anything else is a
:class:`FrameError` whose ``reason`` the pipeline counts.  Only numpy is used.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from adroc.config.perception import PoseConfig
from adroc.errors import InputError
from adroc.perception.base import Image
from adroc.types import BoundingBox


class FrameError(InputError):
    """A frame is unusable (empty, wrong shape or type); ``reason`` is a short key."""

    def __init__(self, reason: str, detail: str) -> None:
        super().__init__(f"unusable frame ({reason}): {detail}")
        self.reason = reason


def to_rgb(frame: object, *, order: str = "bgr") -> Image:
    """Return ``frame`` as a contiguous ``(h, w, 3)`` uint8 RGB array.

    Parameters
    ----------
    frame
        A numpy array as read from OpenCV (``order='bgr'``) or elsewhere (``'rgb'``).
    order
        Channel order of 3- and 4-channel input: 'bgr' (OpenCV) or 'rgb'.
    """
    if order not in ("bgr", "rgb"):
        raise ValueError(f"order must be 'bgr' or 'rgb', got {order!r}")
    if frame is None:
        raise FrameError("undecodable", "no image was decoded")
    if not isinstance(frame, np.ndarray):
        raise FrameError("not_an_array", f"expected a numpy array, got {type(frame).__name__}")
    a: NDArray[np.generic] = frame
    if a.size == 0 or a.ndim not in (2, 3) or a.shape[0] < 1 or a.shape[1] < 1:
        raise FrameError("empty", f"shape {a.shape}")
    if a.ndim == 3 and a.shape[2] not in (1, 3, 4):
        raise FrameError("bad_channels", f"{a.shape[2]} channels (shape {a.shape})")
    a8 = _to_uint8(a)
    if a8.ndim == 2:
        a8 = a8[:, :, None]
    channels = a8.shape[2]
    if channels == 1:
        rgb = np.repeat(a8, 3, axis=2)
    else:
        rgb = a8[:, :, :3]
        if order == "bgr":
            rgb = rgb[:, :, ::-1]
    return np.ascontiguousarray(rgb)


def _to_uint8(a: NDArray[np.generic]) -> NDArray[np.uint8]:
    if a.dtype == np.uint8:
        return a  # type: ignore[return-value]
    if a.dtype == np.uint16:
        shifted: NDArray[np.uint8] = (a.astype(np.uint16) >> 8).astype(np.uint8)
        return shifted
    if a.dtype == np.bool_:
        return a.astype(np.uint8) * np.uint8(255)
    if np.issubdtype(a.dtype, np.floating):
        f = np.nan_to_num(a.astype(np.float32), nan=0.0, posinf=1.0, neginf=0.0)
        return (np.clip(f, 0.0, 1.0) * 255.0 + 0.5).astype(np.uint8)
    if np.issubdtype(a.dtype, np.integer):
        clipped: NDArray[np.uint8] = np.clip(a, 0, 255).astype(np.uint8)
        return clipped
    raise FrameError("bad_dtype", f"dtype {a.dtype}")


def rgb_to_bgr(image: Image) -> Image:
    """RGB -> BGR (OpenCV's order), contiguous."""
    return np.ascontiguousarray(image[:, :, ::-1])


def crop_to_box(image: Image, x_min: float, y_min: float, x_max: float, y_max: float,
                margin: float) -> tuple[Image, int, int]:
    """The part of ``image`` inside the box enlarged by ``margin`` x its size on each side.

    Returns the crop and its top-left corner (x, y) in ``image`` pixels; the whole
    image when the enlarged box is degenerate.
    """
    h, w = image.shape[:2]
    bw, bh = x_max - x_min, y_max - y_min
    x0 = int(max(0.0, np.floor(x_min - margin * bw)))
    y0 = int(max(0.0, np.floor(y_min - margin * bh)))
    x1 = int(min(float(w), np.ceil(x_max + margin * bw)))
    y1 = int(min(float(h), np.ceil(y_max + margin * bh)))
    if x1 - x0 < 2 or y1 - y0 < 2:
        return image, 0, 0
    return np.ascontiguousarray(image[y0:y1, x0:x1]), x0, y0


def pose_input(
    image: Image, box: BoundingBox | None, config: PoseConfig
) -> tuple[Image, int, int]:
    """The image a pose estimator should see: cropped to the box when configured to be.

    Returns the image and the offset (x, y) to add to keypoints found in it.
    """
    if box is None or not config.crop_to_box:
        return image, 0, 0
    return crop_to_box(image, box.x_min, box.y_min, box.x_max, box.y_max, config.crop_margin)

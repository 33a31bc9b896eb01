"""Synthetic Darknet networks for benchmarks and tests.

No diver-detector weights are public (the paper's VDD-C YOLOv4-tiny is not), so
the benchmark times a network with YOLOv4-tiny's real layer layout and random
weights of exactly the right size: the arithmetic, hence the timing, is real;
the detections are meaningless.
"""

from __future__ import annotations

import struct
from pathlib import Path

import numpy as np

from adroc.perception.darknet_cfg import analyse_cfg

_ANCHORS = "10,14, 23,27, 37,58, 81,82, 135,169, 344,319"


def _conv(filters: int, size: int, stride: int = 1, *, bn: bool = True, act: str = "leaky") -> str:
    lines = ["[convolutional]"]
    if bn:
        lines.append("batch_normalize=1")
    lines += [f"filters={filters}", f"size={size}", f"stride={stride}", "pad=1",
              f"activation={act}", ""]
    return "\n".join(lines)


def _csp_block(filters: int) -> str:
    """YOLOv4-tiny's CSP block: conv, split in half, two convs, concat, 1x1, concat, pool."""
    half = filters // 2
    return "\n".join(
        [
            _conv(filters, 3),
            "[route]\nlayers=-1\ngroups=2\ngroup_id=1\n",
            _conv(half, 3),
            _conv(half, 3),
            "[route]\nlayers=-1,-2\n",
            _conv(filters, 1),
            "[route]\nlayers=-6,-1\n",
            "[maxpool]\nsize=2\nstride=2\n",
        ]
    )


def _yolo(mask: str, classes: int) -> str:
    return (
        f"[yolo]\nmask={mask}\nanchors={_ANCHORS}\nclasses={classes}\nnum=6\njitter=.3\n"
        "scale_x_y=1.05\nignore_thresh=.7\ntruth_thresh=1\nrandom=0\nnms_kind=greedynms\n"
        "beta_nms=0.6\n"
    )


def yolov4_tiny_cfg(classes: int = 1, size_px: int = 320) -> str:
    """The text of a cfg with YOLOv4-tiny's layer layout for ``classes`` classes.

    Two YOLO heads (strides 32 and 16), three anchors each; ``size_px`` must be
    a multiple of 32.
    """
    if size_px % 32 or size_px < 32:
        raise ValueError(f"size_px must be a positive multiple of 32, got {size_px!r}")
    head = 3 * (5 + classes)
    parts = [
        f"[net]\nbatch=1\nsubdivisions=1\nwidth={size_px}\nheight={size_px}\nchannels=3\n",
        _conv(32, 3, 2),
        _conv(64, 3, 2),
        # The first CSP block runs on 64 channels, then 128 and 256.
        _csp_block(64),
        _csp_block(128),
        _csp_block(256),
        _conv(512, 3),
        _conv(256, 1),
        _conv(512, 3),
        _conv(head, 1, bn=False, act="linear"),
        _yolo("3,4,5", classes),
        "[route]\nlayers=-4\n",
        _conv(128, 1),
        "[upsample]\nstride=2\n",
        "[route]\nlayers=-1,23\n",
        _conv(256, 3),
        _conv(head, 1, bn=False, act="linear"),
        _yolo("0,1,2", classes),
    ]
    return "\n".join(parts)


def write_weights(path: str | Path, parameters: np.ndarray, *, seen: int = 0) -> None:
    """Write a Darknet weights file: header (0, 2, 0, seen as int64) + float32 parameters."""
    data = np.ascontiguousarray(parameters, dtype="<f4")
    with Path(path).open("wb") as fh:
        fh.write(struct.pack("<3iq", 0, 2, 0, seen))
        fh.write(data.tobytes())


def write_random_network(
    directory: str | Path, *, classes: int = 1, size_px: int = 320, seed: int = 0
) -> tuple[Path, Path]:
    """Write a YOLOv4-tiny-layout cfg and random weights of the right size; return both paths.

    Convolution weights are He-initialised (N(0, 2 / fan-in)), biases and batch-norm
    means 0, scales and variances 1, so activations stay finite and of ordinary size.
    """
    d = Path(directory)
    d.mkdir(parents=True, exist_ok=True)
    cfg = d / f"yolov4-tiny-{classes}c-{size_px}.cfg"
    cfg.write_text(yolov4_tiny_cfg(classes, size_px), encoding="utf-8")
    net = analyse_cfg(cfg)
    rng = np.random.default_rng(seed)
    chunks = []
    for layer in net.layers:
        blocks = dict(layer.blocks)
        filters = blocks.get("biases", 1)
        for name, n in layer.blocks:
            if name == "weights":
                fan_in = max(1, n // filters)
                chunks.append(rng.normal(0.0, np.sqrt(2.0 / fan_in), n))
            elif name in ("scales", "rolling_variance"):
                chunks.append(np.ones(n))
            else:
                chunks.append(np.zeros(n))
    params = np.concatenate(chunks).astype(np.float32) if chunks else np.zeros(0, np.float32)
    assert params.size == net.parameter_count
    weights = d / f"yolov4-tiny-{classes}c-{size_px}.weights"
    write_weights(weights, params)
    return cfg, weights


def zoom_frame(
    photo: np.ndarray,
    scale: float,
    centre_xy: tuple[float, float],
    width_px: int = 640,
    height_px: int = 480,
    background: tuple[int, int, int] = (20, 70, 90),
) -> np.ndarray:
    """``photo`` scaled by ``scale`` about ``centre_xy`` and placed at the centre of a frame.

    Used to make an "approach" video from a still photograph: as ``scale`` grows the
    person fills more of the frame, as if the camera moved closer.  Returns the frame
    in ``photo``'s channel order; uncovered parts are ``background``.
    """
    import cv2

    cx, cy = centre_xy
    # Affine map photo -> frame: x' = scale * (x - cx) + width / 2.
    m = np.array([[scale, 0.0, width_px / 2 - scale * cx],
                  [0.0, scale, height_px / 2 - scale * cy]], dtype=np.float64)
    out: np.ndarray = cv2.warpAffine(
        photo, m, (width_px, height_px), flags=cv2.INTER_LINEAR,
        borderMode=cv2.BORDER_CONSTANT, borderValue=background,
    )
    return out

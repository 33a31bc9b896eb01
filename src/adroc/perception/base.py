"""The two perception protocols and the image convention they share.

An image is a numpy array ``(height, width, 3)`` of ``uint8`` in **RGB** order
(use :func:`adroc.perception.images.to_rgb` to normalise grayscale, RGBA or
OpenCV's BGR frames).  Coordinates in the results are pixels of that image,
origin top-left, x right, y down, as everywhere in adroc.

Lifecycle (as in py_trees): ``__init__`` stores the configuration and loads
nothing; :meth:`setup` loads the model (and raises InputError or
DependencyNotInstalled saying why it cannot); :meth:`shutdown` releases it.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from adroc.types import BoundingBox, Shoulders

Image = NDArray[np.uint8]
"""An RGB image, shape (height, width, 3), dtype uint8."""


@runtime_checkable
class Detector(Protocol):
    """Finds divers: image -> boxes with confidence and class label."""

    name: str
    """The backend's registry name (e.g. 'darknet')."""

    def setup(self) -> None:
        """Load the model; raise InputError/DependencyNotInstalled saying why it cannot."""
        ...

    def detect(self, image: Image) -> tuple[BoundingBox, ...]:
        """Boxes found in ``image`` (after threshold, NMS and class filter), best first."""
        ...

    def shutdown(self) -> None:
        """Release the model (idempotent)."""
        ...


@runtime_checkable
class PoseEstimator(Protocol):
    """Finds shoulders: image (and optionally a detector box) -> shoulders with confidences."""

    name: str
    """The backend's registry name (e.g. 'mediapipe')."""

    def setup(self) -> None:
        """Load the model; raise InputError/DependencyNotInstalled saying why it cannot."""
        ...

    def estimate(self, image: Image, box: BoundingBox | None = None) -> tuple[Shoulders, ...]:
        """Shoulders of the people in ``image``; with ``box``, the backend may crop to it."""
        ...

    def shutdown(self) -> None:
        """Release the model (idempotent)."""
        ...

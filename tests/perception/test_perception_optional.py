"""The one optional-import helper and the messages its users give (unchanged wording)."""

from __future__ import annotations

import sys

import pytest

from adroc._optional import require
from adroc.errors import DependencyNotInstalled
from adroc.perception import _deps
from adroc.viz import video


def _missing(monkeypatch, name):
    """Make ``import name`` fail; return the ImportError text Python then gives."""
    monkeypatch.setitem(sys.modules, name, None)
    try:
        __import__(name)
    except ImportError as exc:
        return str(exc)
    raise AssertionError("the import did not fail")


def test_require_returns_the_module():
    import math

    assert require("math", "perception", "math") is math


def test_require_names_the_extra_and_chains_the_import_error(monkeypatch):
    err = _missing(monkeypatch, "cv2")
    with pytest.raises(DependencyNotInstalled) as info:
        require("cv2", "sim", "OpenCV", name_module=True)
    assert str(info.value) == f"OpenCV (cv2: {err}) is not installed: pip install 'adroc[sim]'"
    assert info.value.extra == "sim" and isinstance(info.value.__cause__, ImportError)
    assert isinstance(info.value, ImportError)


@pytest.mark.parametrize(("call", "module", "what"), [
    (_deps.import_cv2, "cv2", "OpenCV (cv2: {})"),
    (video.import_cv2, "cv2", "OpenCV (cv2: {})"),
    (_deps.import_onnxruntime, "onnxruntime", "onnxruntime ({})"),
    (_deps.import_mediapipe, "mediapipe", "MediaPipe ({})"),
])
def test_each_import_helper_keeps_its_message(monkeypatch, call, module, what):
    err = _missing(monkeypatch, module)
    with pytest.raises(DependencyNotInstalled) as info:
        call()
    expected = what.format(err) + " is not installed: pip install 'adroc[perception]'"
    assert str(info.value) == expected


def test_darknet_to_onnx_says_onnx_is_missing_before_reading_files(monkeypatch, tmp_path):
    from adroc.perception.darknet_onnx import darknet_to_onnx

    err = _missing(monkeypatch, "onnx")
    with pytest.raises(DependencyNotInstalled) as info:
        darknet_to_onnx(tmp_path / "none.cfg", tmp_path / "none.weights")
    assert str(info.value) == f"onnx ({err}) is not installed: pip install 'adroc[perception]'"

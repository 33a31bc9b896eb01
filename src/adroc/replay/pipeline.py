"""Images in, DRPs (and, in replay, ADROC's commands) out.

The detector and the pose estimator each run at their configured rate in the
*video's* time (the paper's 15 Hz and 10 Hz modules): a module runs on a frame
when that frame's timestamp has reached its next slot ``t0 + k / rate``, so a
replay gives the same result on any machine, however fast.  Their outputs go
into the core as :class:`~adroc.types.PerceptionFrame` s, into an
:class:`~adroc.core.adroc.Adroc`: the DRP reported for a frame is that runner's
own (``last_drp``, estimated on its schedule at ``drp.rate_hz`` and reported while
it is fresh), never a second estimate.  In replay mode the runner's state and
command are reported too: what ADROC would have commanded.  The modules' slots
are :class:`~adroc.core.schedule.RateSchedule` s, the runner's own type.
"""

from __future__ import annotations

import time
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass

from adroc.config import AdrocConfig, DetectorConfig, PoseConfig
from adroc.core.adroc import Adroc
from adroc.core.drp import DRPEstimator, is_fresh, select_diver_box
from adroc.core.schedule import SLOT_TOLERANCE_S, RateSchedule
from adroc.core.targeting import TrackView
from adroc.perception.base import Detector, Image, PoseEstimator
from adroc.types import DRP, BoundingBox, Command, PerceptionFrame, Shoulders, State


@dataclass(frozen=True, slots=True)
class FrameResult:
    """What the pipeline made of one frame."""

    timestamp_s: float
    boxes: tuple[BoundingBox, ...] | None
    """Detector output on this frame, None if the detector did not run on it."""
    shoulders: tuple[Shoulders, ...] | None
    """Pose output on this frame, None if the pose estimator did not run on it."""
    drp: DRP | None
    state: State | None
    """Replay only: the state machine's state after this frame."""
    command: Command | None
    """Replay only: the command ADROC would send after this frame."""
    detector_ms: float
    pose_ms: float
    last_box: BoundingBox | None
    """The newest diver box still in use (for drawing), whichever frame it came from."""
    last_shoulders: Shoulders | None
    tracks: tuple[TrackView, ...] = ()
    """With a ``targeting`` policy: every confirmed diver track (predicted box, id, target)."""


class Pipeline:
    """Detector and pose at their rates -> the core.

    Parameters
    ----------
    config
        The ADROC configuration (its ``drp`` section, and in replay everything).
    detector, pose
        Backends after ``setup()``; either may be None, not both.
    detector_rate_hz, pose_rate_hz
        How often each runs, in video time [Hz] (default: ``config.perception``'s
        ``detector.rate_hz`` and ``pose.rate_hz``, or those sections' defaults).
    replay
        Report the runner's state and command for each frame, not only its DRP.
    parallel
        When both modules are due on one frame, run the detector in a worker thread
        while the pose estimator runs (both release the GIL, so two cores are used).
        The pose estimator is then handed the previous detector box, not this
        frame's, so results stay independent of timing.  Call :meth:`close` after.
    """

    def __init__(
        self,
        config: AdrocConfig,
        detector: Detector | None,
        pose: PoseEstimator | None,
        *,
        detector_rate_hz: float | None = None,
        pose_rate_hz: float | None = None,
        replay: bool = False,
        parallel: bool = False,
    ) -> None:
        if detector is None and pose is None:
            raise ValueError("the pipeline needs a detector, a pose estimator, or both")
        self.config = config
        self.detector = detector
        self.pose = pose
        sections = config.perception
        if detector_rate_hz is None:
            detector_rate_hz = (sections.detector or DetectorConfig()).rate_hz
        if pose_rate_hz is None:
            pose_rate_hz = (sections.pose or PoseConfig()).rate_hz
        # Frames carry decimal stamps (i / fps): a slot is reached to within the tolerance.
        self._det_schedule = RateSchedule(detector_rate_hz, tolerance_s=SLOT_TOLERANCE_S)
        self._pose_schedule = RateSchedule(pose_rate_hz, tolerance_s=SLOT_TOLERANCE_S)
        self.adroc = Adroc(config)
        """The runner the frames go into; its DRP is the one reported."""
        self.replay = replay
        self.estimator: DRPEstimator = self.adroc.estimator
        self._last_box: tuple[float, BoundingBox] | None = None
        self._last_shoulders: tuple[float, Shoulders] | None = None
        self.detector_runs = 0
        self.pose_runs = 0
        self.detector_s = 0.0
        self.pose_s = 0.0
        self.parallel = parallel
        self._executor: ThreadPoolExecutor | None = None

    def close(self) -> None:
        """Stop the worker thread of ``parallel`` mode (backends are not shut down)."""
        if self._executor is not None:
            self._executor.shutdown(wait=True)
            self._executor = None

    def _timed_detect(self, image: Image) -> tuple[tuple[BoundingBox, ...], float]:
        assert self.detector is not None
        start = time.perf_counter()
        boxes = self.detector.detect(image)
        return boxes, time.perf_counter() - start

    def _fresh(self, item: tuple[float, object] | None, t: float) -> bool:
        """The estimator's age rule, so what is drawn is what the estimator may use."""
        drp = self.config.drp
        return item is not None and is_fresh(item[0], t, drp.observation_timeout_s,
                                             drp.timeout_inclusive)

    def _took_detector(
        self, boxes: tuple[BoundingBox, ...], elapsed: float, t: float, w: int, h: int
    ) -> float:
        self.detector_s += elapsed
        self.detector_runs += 1
        if self.estimator.targeting is not None:
            return 1e3 * elapsed  # the target's box is known once the core has the frame
        # The estimator's own choice (it counts the rejections; this call does not).
        best = select_diver_box(boxes, self.config.drp, w, h)
        self._last_box = None if best is None else (t, best)
        return 1e3 * elapsed

    def process(self, timestamp_s: float, image: Image) -> FrameResult:
        """Run whatever is due on ``image`` (RGB) taken at ``timestamp_s`` [s]."""
        t = timestamp_s
        h, w = image.shape[:2]
        boxes: tuple[BoundingBox, ...] | None = None
        shoulders: tuple[Shoulders, ...] | None = None
        det_ms = pose_ms = 0.0
        det_due = self.detector is not None and self._det_schedule.take(t)
        pose_due = self.pose is not None and self._pose_schedule.take(t)
        pending: Future[tuple[tuple[BoundingBox, ...], float]] | None = None
        if det_due and pose_due and self.parallel:
            if self._executor is None:
                self._executor = ThreadPoolExecutor(1, thread_name_prefix="adroc-detector")
            pending = self._executor.submit(self._timed_detect, image)
        elif det_due:
            boxes, elapsed = self._timed_detect(image)
            det_ms = self._took_detector(boxes, elapsed, t, w, h)
        if pose_due and self.pose is not None:
            hint = self._last_box[1] if self._last_box and self._fresh(self._last_box, t) else None
            start = time.perf_counter()
            shoulders = self.pose.estimate(image, hint)
            elapsed = time.perf_counter() - start
            pose_ms = 1e3 * elapsed
            self.pose_s += elapsed
            self.pose_runs += 1
            self._last_shoulders = (t, shoulders[0]) if shoulders else None
        if pending is not None:
            boxes, elapsed = pending.result()
            det_ms = self._took_detector(boxes, elapsed, t, w, h)
        frame = PerceptionFrame(t, w, h, boxes, shoulders)
        self.adroc.observe(frame)
        step_command = self.adroc.step(t)
        state = self.adroc.state if self.replay else None
        command = step_command if self.replay else None
        drp = self.adroc.last_drp  # Adroc's own DRP, made on its schedule, while in use
        if drp is not None and not self._fresh((drp.observed_at_s, drp), t):
            drp = None
        tracks: tuple[TrackView, ...] = ()
        if self.estimator.targeting is not None:  # the target's own box, drawn and cropped on
            target_box = self.estimator.box_in_use(t)
            self._last_box = None if target_box is None else (t, target_box)
            tracks = self.estimator.targeting.views(t)
        last_box = self._last_box[1] if self._fresh(self._last_box, t) and self._last_box else None
        last_sh = (
            self._last_shoulders[1]
            if self._last_shoulders and self._fresh(self._last_shoulders, t)
            else None
        )
        return FrameResult(t, boxes, shoulders, drp, state, command, det_ms, pose_ms, last_box,
                           last_sh, tracks)

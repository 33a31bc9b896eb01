"""The ``controller.degraded`` section: approaching on one rear thruster (issue 15, faults).

A vehicle that yaws by differential rear thrust (LoCO: rear port and rear starboard,
each mixed ``surge ± yaw``) that loses one of them can no longer surge without turning:
forward thrust of the survivor turns the nose towards the dead side, reverse thrust
turns it away.  :mod:`adroc.core.degraded` detects that from what the core sees (its own
commands and the diver's image bearing) and then approaches in a zig-zag of strong
pulses in the wanted direction and weak ones back.  Off by default.
"""

from __future__ import annotations

from dataclasses import dataclass

from adroc._validate import check_fields, check_in_range, check_positive
from adroc.errors import ConfigError

__all__ = ["DegradedConfig"]


@dataclass(frozen=True)
class DegradedConfig:
    """Detect a failed rear thruster and approach on the other one.

    **Detection.** Each thruster's setpoint is ``surge + yaw`` (port) or ``surge - yaw``
    (starboard).  Under "port failed" the bearing moves as the starboard setpoint says
    (forward: the nose to port, the diver to the right in the image); healthy, as the yaw
    command says.  Only new observations count (a filter's prediction says nothing about
    the vehicle), and only where the two predictions disagree and the survivor's
    setpoint (both commands low-passed with ``tau_s``) is at least ``min_setpoint``.
    There a bearing rate (``d error_yaw / dt``, low-passed with ``tau_s``) the failed
    side's way of at least ``min_bearing_rate``, and no faster than one thruster can turn
    the vehicle (``max_bearing_rate``), adds the time to that side's evidence; one as
    large the healthy way takes it off.  The first ``2 tau_s`` after a reset of the
    controller count for nothing (the search's turn is still in the bearing).  At
    ``detect_s`` of evidence the side is taken as failed, and stays so (every reset of
    the controller keeps it), unless the vehicle then does not turn as a one-thruster
    vehicle must (see ``phase_timeout_s``).

    **Approach.** The survivor alone, as a surge command (the dead thruster's share is
    lost either way): a relay on the bearing error.  The phase that turns the diver
    towards the image's right runs until ``error_yaw`` reaches ``+switch_error``
    (mirrored for the other), so the heading zig-zags about the diver.  The pulse in the
    direction the surge loop (or profile) wants, ``u``, is ``max(|u|, min_pulse)``; the
    other is ``max(weak_ratio * |u|, min_pulse)``: a turn rate grows as
    the square root of thrust and the surge impulse as thrust, so strong-and-short against
    weak-and-long nets progress with no net turn.  From ``recover_error`` on, every pulse
    is the speed cap.  Every pulse is within the speed cap; yaw is 0, pitch the PID's.
    """

    enabled: bool = False
    """Detect a failed rear thruster and, once detected, approach on the other one."""
    tau_s: float = 0.2
    """Time constant of the low-pass on the commands and the bearing rate [s]
    (the thrusters' and the perception's lag)."""
    min_setpoint: float = 0.15
    """Smallest low-passed setpoint of the surviving thruster that counts as evidence."""
    min_bearing_rate: float = 0.15
    """Bearing rate the failed side's way that counts as evidence [image widths/s]
    (LoCO with a failed rear thruster: 0.25-0.4 at the speed cap's setpoints)."""
    max_bearing_rate: float = 0.9
    """Fastest bearing rate a one-thruster turn can make at a full setpoint [image
    widths/s]; at setpoint ``c`` it is this times ``sqrt(|c|)`` (quadratic drag), and a
    faster one the failed side's way (a push from outside) is no evidence.  LoCO: a full
    setpoint turns it at ~0.55 rad/s, ~0.44 image widths/s with its 64 deg view; twice
    that."""
    detect_s: float = 1.2
    """Evidence needed to take a thruster as failed [s] (0.8 detects sooner, but through
    ArduSub's STABILIZE chain it fires on healthy vehicles: docs/adroc-plus.md)."""
    switch_error: float = 0.05
    """|error_yaw| at which the zig-zag turns back (image widths, at most 0.45)."""
    recover_error: float = 0.2
    """|error_yaw| from which every pulse is the speed cap: a diver near the image border
    is turned back to fast, whatever the progress costs (image widths)."""
    weak_ratio: float = 0.17
    """The pulse against the wanted direction as a fraction of the wanted one
    (0.17 = (sqrt 2 - 1)^2 maximises the net thrust of a cycle)."""
    min_pulse: float = 0.1
    """Smallest pulse, so the vehicle can always turn (a fraction, <= the speed cap)."""
    phase_timeout_s: float = 3.0
    """A zig-zag phase that has not turned the bearing past ``switch_error`` in this long
    says the vehicle is not a one-thruster one: the detection is withdrawn [s]."""

    def __post_init__(self) -> None:
        path = "controller.degraded"
        check_fields(self, path)
        check_positive(self.tau_s, f"{path}.tau_s")
        check_in_range(self.min_setpoint, f"{path}.min_setpoint", 0.0, 1.0, low_open=True)
        check_in_range(self.min_bearing_rate, f"{path}.min_bearing_rate", 0.0, 10.0,
                       low_open=True)
        check_in_range(self.max_bearing_rate, f"{path}.max_bearing_rate", 0.0, 100.0,
                       low_open=True)
        check_in_range(self.detect_s, f"{path}.detect_s", 0.0, 60.0, low_open=True)
        check_in_range(self.switch_error, f"{path}.switch_error", 0.0, 0.45, low_open=True)
        check_in_range(self.recover_error, f"{path}.recover_error", 0.0, 0.5, low_open=True)
        if self.recover_error <= self.switch_error:
            raise ConfigError(f"{path}.recover_error must be > switch_error "
                              f"({self.switch_error!r}), got {self.recover_error!r}")
        check_in_range(self.weak_ratio, f"{path}.weak_ratio", 0.0, 1.0)
        check_in_range(self.min_pulse, f"{path}.min_pulse", 0.0, 1.0, low_open=True)
        check_in_range(self.phase_timeout_s, f"{path}.phase_timeout_s", 0.0, 60.0,
                       low_open=True)

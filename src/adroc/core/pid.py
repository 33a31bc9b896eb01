"""One PID axis, in the manner of simple-pid: time is injected, state is explicit."""

from __future__ import annotations

import math
from dataclasses import dataclass

from adroc.config import PIDConfig


@dataclass(frozen=True, slots=True)
class PIDComponents:
    """The three terms of the last update, for logging."""

    p: float
    i: float
    d: float


class PID:
    """A PID controller on an error signal.

    ``u = sign * (kp*e + ki*∫e dt + kd*de/dt)`` where the derivative is passed
    through a first-order low-pass filter with time constant ``derivative_tau_s``
    and the first update after a reset has no derivative term (no kick).
    Anti-windup clamps ``|ki*∫e|`` to ``integral_limit``; errors inside the
    deadzone count as zero.  Output is limited to ``[-output_limit, output_limit]``.

    With ``derivative="released"`` the derivative is the authors' released PID's:
    its estimate ``x`` starts at the first difference quotient and is then updated
    per sample as ``x <- a*x + kp*a*de`` with ``a = Td / (Td + dt)``, ``Td = kd / kp``
    and ``de`` the error's change (not divided by ``dt``); the term is ``kd * x``,
    which for a steady ramp is ``kd**2 * de/dt``.  With ``deadzone_on="output"`` an
    output with ``|u| <= deadzone`` becomes 0 instead of errors inside it.

    Integral rules (off by default): with ``integral_zone`` the integral advances only
    while ``|e| < integral_zone``; with ``conditional_integration`` it does not advance
    while the output is saturated and the error would drive it further.  ``update``'s
    ``scale`` multiplies all three gains (a gain schedule).

    Parameters
    ----------
    config
        Gains and filter settings.
    output_limit
        Symmetric output limit (the speed cap).
    derivative
        'filtered' (above) or 'released'.
    deadzone_on
        'error' or 'output'.
    """

    def __init__(
        self,
        config: PIDConfig,
        output_limit: float = 1.0,
        derivative: str = "filtered",
        deadzone_on: str = "error",
    ) -> None:
        self._config = config
        self.output_limit = output_limit
        self._released_derivative = derivative == "released"
        self._output_deadzone = deadzone_on == "output"
        # The config is frozen: read it once, not on every update.
        self._kp, self._ki, self._kd = config.kp, config.ki, config.kd
        self._deadzone = config.deadzone
        self._tau_s = config.derivative_tau_s
        self._sign = config.sign
        self._integral_bound = config.integral_limit / config.ki if config.ki > 0.0 else math.inf
        self._integral_zone = math.inf if config.integral_zone is None else config.integral_zone
        self._conditional = config.conditional_integration
        self.reset()

    @property
    def config(self) -> PIDConfig:
        """Gains and filter settings (fixed at construction)."""
        return self._config

    @property
    def components(self) -> PIDComponents:
        """The P, I and D terms of the last update (all 0 after a reset)."""
        return PIDComponents(self._p, self._i, self._d)

    def reset(self) -> None:
        """Clear the integral, the derivative filter and the sample count."""
        self._integral = 0.0
        self._last_error: float | None = None
        self._derivative = 0.0
        self._derivative_started = False
        self.samples = 0
        self._p = self._i = self._d = 0.0

    def update(self, error: float, dt: float, scale: float = 1.0) -> float:
        """Advance by ``dt`` [s] with the new ``error``; return the limited output.

        A non-finite error, or a ``dt`` that is negative or not finite, leaves the state
        unchanged and returns 0.  ``dt == 0`` (the first update after a reset, or a
        repeat at the same time) is a sample: it returns ``sign * (kp*e + I + D)`` with
        the I and D terms held at their last values (no integral and no derivative
        step), counts towards ``samples``, and becomes the error the next derivative
        is taken from.
        ``scale`` (finite, >= 0) multiplies kp, ki and kd for this update.
        """
        if not (math.isfinite(error) and math.isfinite(dt)) or dt < 0.0:
            return 0.0
        if not self._output_deadzone and abs(error) < self._deadzone:
            error = 0.0
        if not (math.isfinite(scale) and scale >= 0.0):
            scale = 0.0
        # With scale == 1.0 every product below equals the unscheduled one exactly
        # (multiplying by 1.0 is exact), so a schedule that is off changes no bit.
        p = scale * self._kp * error
        if self._ki > 0.0 and dt > 0.0 and abs(error) < self._integral_zone:
            self._integrate(error, dt, p, scale)
        i = scale * self._ki * self._integral
        if self._last_error is not None and dt > 0.0:
            if self._released_derivative:
                self._derivative = self._released_derivative_step(error - self._last_error, dt)
            else:
                raw = (error - self._last_error) / dt
                tau = self._tau_s
                alpha = dt / (tau + dt) if tau > 0.0 else 1.0
                self._derivative += alpha * (raw - self._derivative)
        d = scale * self._kd * self._derivative
        self._last_error = error
        self.samples += 1
        self._p, self._i, self._d = p, i, d
        return self._limit(self._sign * (p + i + d))

    def _integrate(self, error: float, dt: float, p: float, scale: float) -> None:
        """Advance the integral by ``error * dt``, clamped, unless conditional integration holds it.

        Held: the output (P and I, before the derivative) already saturated in the error's
        direction.
        """
        bound = self._integral_bound
        new = max(-bound, min(bound, self._integral + error * dt))
        if self._conditional:
            u = self._sign * (p + scale * self._ki * new)
            if abs(u) >= self.output_limit and u * self._sign * error > 0.0:
                return
        self._integral = new

    def _limit(self, out: float) -> float:
        """The output deadzone and the symmetric limit (0 for a non-finite output)."""
        if not math.isfinite(out):
            return 0.0
        if self._output_deadzone and abs(out) <= self._deadzone:
            return 0.0
        limit = self.output_limit  # max(-limit, min(limit, out)), without the two calls
        return limit if out >= limit else (-limit if out <= -limit else out)

    def _released_derivative_step(self, de: float, dt: float) -> float:
        """The released PID's derivative estimate after an error change ``de`` over ``dt``."""
        if not self._derivative_started:
            self._derivative_started = True
            return de / dt
        if self._kp <= 0.0:
            return 0.0  # Td = kd / kp is undefined; the released PID's kd was kp * Td = 0
        td = self._kd / self._kp
        a = td / (td + dt)
        return a * self._derivative + self._kp * a * de

    def __repr__(self) -> str:
        c = self._config
        return (
            f"PID(kp={c.kp}, ki={c.ki}, kd={c.kd}, sign={c.sign:+.0f}, "
            f"limit={self.output_limit})"
        )

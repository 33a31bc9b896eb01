"""Fit the ArduSub chain's thrust curve, thrust = max x s ** e, to public thruster data.

``s`` is the PWM offset beyond the ESC's deadband over the rest of the 400 us range
(``adroc.sim.vehicle.actuation.esc_thrust_n``); ``e`` is fitted by least squares on thrust,
forward and reverse apart, each half normalised by its own maximum. Sources
(docs/sources.md#actuation-chain):

* T100 (LoCO): a published thrust-against-PWM table, Waterloo-Aquadrone/aquadrone-core,
  ``thruster_control/config/pwm_thrust_conversion.csv``; below, its points every 50 us.
* T200 (BlueROV2): a public polynomial fit of PWM against thrust at 12 V, nsk126/AUVMEC,
  ``README.md``; sampled below at 60 thrusts per half.

Run: ``python docs/results/pool-ardusub/fit_thrust_curve.py``. It prints the fitted
exponents beside the vehicle profiles' ``[actuation]`` figures. For your own thrusters:
``... fit_thrust_curve.py --table thrust.csv --deadband-us 25``, a CSV with a header and
two columns, the PWM [us] and the thrust (any unit, signed: reverse negative), over the
whole 1100..1900 us range; it prints the exponents to put in a copy of your vehicle's
profile (``curve_exponent``, ``reverse_curve_exponent``, ``esc_deadband_us``).
"""

from __future__ import annotations

import warnings

import numpy as np

T100_PWM_US = np.arange(1100, 1901, 50)
T100_THRUST_KGF = np.array([-1.768, -1.400, -1.105, -0.791, -0.582, -0.368, -0.168, -0.032,
                            0.0, 0.064, 0.309, 0.614, 0.964, 1.305, 1.727, 2.182, 2.518])
T100_DEADBAND_US = 25.0
"""The table has no thrust at 1480-1520 us and some at 1470 and 1530 us."""


def t200_pwm_us(thrust_kgf: np.ndarray) -> np.ndarray:
    """nsk126/AUVMEC's cubic fits of PWM [us] against T200 thrust [kgf] at 12 V."""
    f = thrust_kgf
    forward = 3.771 * f**3 - 31.19 * f**2 + 159.9 * f + 1540.0
    reverse = 7.359 * f**3 + 47.59 * f**2 + 199.2 * f + 1461.0
    return np.where(f >= 0.0, forward, reverse)


def fit_exponent(offset_us: np.ndarray, thrust: np.ndarray,
                 deadband_us: float) -> tuple[float, float]:
    """The exponent e of ``|thrust| / max = s ** e`` by least squares, and the rms error.

    ``offset_us`` and ``thrust`` are one half of the curve (all forward or all reverse),
    with the half's maximum at the largest offset; the rms error is in thrust's units.
    """
    offset = np.abs(offset_us)
    magnitude = np.abs(thrust)
    peak = magnitude[np.argmax(offset)]
    s = np.clip((offset - deadband_us) / (400.0 - deadband_us), 0.0, None)

    def rms(e: float) -> float:
        return float(np.sqrt(np.mean((peak * s**e - magnitude) ** 2)))

    grid = np.linspace(0.5, 4.0, 3501)  # 0.001 steps over the profiles' allowed range
    errors = [rms(e) for e in grid]
    best = float(grid[int(np.argmin(errors))])
    return best, rms(best)


def fits() -> dict[str, tuple[float, float]]:
    """Each thruster half's (exponent, rms error [kgf])."""
    out = {}
    offset = T100_PWM_US - 1500.0
    for name, half in (("T100 forward", offset >= 0.0), ("T100 reverse", offset <= 0.0)):
        out[name] = fit_exponent(offset[half], T100_THRUST_KGF[half], T100_DEADBAND_US)
    grid = np.linspace(-5.0, 5.0, 1_000_001)  # kgf, 1e-5 apart; the fits are monotonic here
    pwm = t200_pwm_us(grid)
    forward_max = float(grid[grid >= 0.0][np.argmin(np.abs(pwm[grid >= 0.0] - 1900.0))])
    reverse_max = float(grid[grid <= 0.0][np.argmin(np.abs(pwm[grid <= 0.0] - 1100.0))])
    for name, top, deadband in (("T200 forward", forward_max, 40.0),
                                ("T200 reverse", reverse_max, 39.0)):
        thrust = np.linspace(0.0, top, 60)[1:]
        out[name] = fit_exponent(t200_pwm_us(thrust) - 1500.0, thrust, deadband)
    return out


def fit_table(path: str, deadband_us: float) -> dict[str, tuple[float, float]]:
    """Each half's (exponent, rms error) of a CSV table of PWM [us] and signed thrust."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # an empty file: said below, in one line
            data = np.genfromtxt(path, delimiter=",", skip_header=1, usecols=(0, 1))
    except (OSError, ValueError) as exc:
        raise SystemExit(f"{path}: cannot read it as a CSV of two numbers a row: {exc}") from None
    if data.ndim != 2 or len(data) < 4 or not np.all(np.isfinite(data)):
        raise SystemExit(f"{path}: need a header and at least 4 rows of two numbers")
    offset, thrust = data[:, 0] - 1500.0, data[:, 1]
    out = {}
    for name, half in (("forward", offset > deadband_us), ("reverse", offset < -deadband_us)):
        if half.sum() < 2:
            raise SystemExit(f"{path}: fewer than 2 {name} rows beyond the deadband")
        out[name] = fit_exponent(offset[half], thrust[half], deadband_us)
    return out


def main() -> None:
    """Print each fit beside the profile's figure (or fit ``--table``)."""
    import argparse

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--table", help="CSV: PWM [us], signed thrust (a header row first)")
    ap.add_argument("--deadband-us", type=float, default=25.0,
                    help="no thrust within this of 1500 us (default: 25)")
    args = ap.parse_args()
    if args.table:
        for name, (exponent, error) in fit_table(args.table, args.deadband_us).items():
            print(f"{name}: exponent {exponent:.3f} (rms {error:.4g} in the table's unit)")
        return
    from adroc.sim.vehicle.actuation import actuation_params
    from adroc.sim.vehicle.profile import load_vehicle_profile

    profiles = {name: actuation_params(load_vehicle_profile(name).actuation)
                for name in ("loco", "bluerov2")}
    for name, (exponent, error) in fits().items():
        vehicle = "loco" if name.startswith("T100") else "bluerov2"
        p = profiles[vehicle]
        used = p.reverse_exponent if name.endswith("reverse") else p.curve_exponent
        print(f"{name}: exponent {exponent:.3f} (rms {error:.4f} kgf); "
              f"{vehicle}.toml uses {used:g}")


if __name__ == "__main__":
    main()

"""Closed loop across processes (adroc sim-vehicle + adroc mavlink --perception sim) beside
in-process runs of the same scenarios and seeds, with the pool's trial rules.

Run from the repository root:  python docs/results/pool-ardusub/cross_process.py [--speed 5]
(localhost UDP only).  The two sides share the scenario and seed, not their random draws'
timing: across processes the camera is rendered when the pose arrives, so runs agree in
distribution, not trial by trial.
"""

from __future__ import annotations

import argparse
import json
import signal
import socket
import subprocess
import sys

from adroc.config import load_preset
from adroc.experiments.rules import DEFAULT_TOLERANCE_M, classify_trial
from adroc.experiments.summary import wilson_interval
from adroc.sim.scenario import Scenario
from adroc.sim.closed_loop import run_adroc
from adroc.types import State, Transition

ADROC = [sys.executable, "-m", "adroc"]


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def cross(distance: float, angle: float, seed: int, actuation: str, speed: float,
          limit_s: float) -> tuple[bool, float, dict]:
    port = free_port()
    vehicle = subprocess.Popen([*ADROC, "sim-vehicle", "--connection", f"udpout:127.0.0.1:{port}",
                                "--speed", str(speed), "--actuation", actuation],
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        link = subprocess.run(
            [*ADROC, "mavlink", "--connection", f"udpin:127.0.0.1:{port}", "--perception", "sim",
             "--distance", str(distance), "--angle", str(angle), "--seed", str(seed),
             "--speed", str(speed), "--arm", "--duration", str(limit_s), "--json"],
            capture_output=True, text=True, timeout=limit_s / speed + 60)
    finally:
        vehicle.send_signal(signal.SIGTERM)
        vehicle.wait(timeout=10)
    s = json.loads(link.stdout.strip().splitlines()[-1])
    t0 = s["adroc_start_s"]
    transitions = [Transition(t["time_s"] - t0, State(t["from"]), State(t["to"]), t["reason"])
                   for t in s["transitions"]]
    end = transitions[-1].time_s if s["final_state"] == "CONCLUDE" else limit_s - t0
    outcome = classify_trial(transitions, end_time_s=end,
                             distance_at_conclude_m=s["distance_at_conclude_m"],
                             ideal_distance_m=s["ideal_distance_m"],
                             tolerance_m=DEFAULT_TOLERANCE_M)
    return outcome.success, outcome.time_s, s["failsafes"]


def local(distance: float, angle: float, seed: int, actuation: str) -> tuple[bool, float]:
    r = run_adroc(Scenario(distance_m=distance, angle_deg=angle, actuation=actuation),
                  load_preset("paper"), seed=seed, log=False)
    o = classify_trial(r.transitions, end_time_s=r.end_time_s,
                       distance_at_conclude_m=r.distance_at_conclude_m,
                       ideal_distance_m=r.ideal_distance_m, tolerance_m=DEFAULT_TOLERANCE_M)
    return o.success, o.time_s


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--speed", type=float, default=5.0)
    ap.add_argument("--seeds", type=int, default=2)
    ap.add_argument("--limit", type=float, default=60.0, help="time limit of a run [s]")
    ap.add_argument("--actuation", nargs="+", default=["ideal", "ardusub"])
    args = ap.parse_args()
    print("| actuation | side | successes (95 % CI) | mean time of successes | failsafes |")
    print("|---|---|---|---|---|")
    for actuation in args.actuation:
        sides: dict[str, list[tuple[bool, float]]] = {"in-process": [], "two processes": []}
        fs: dict[str, int] = {}
        for seed in range(args.seeds):
            for distance in (3.0, 6.0, 9.0):
                for angle in (0.0, 45.0, 90.0):
                    sides["in-process"].append(local(distance, angle, seed, actuation))
                    ok, t, failsafes = cross(distance, angle, seed, actuation, args.speed,
                                             args.limit)
                    sides["two processes"].append((ok, t))
                    for k, v in failsafes.items():
                        fs[k] = fs.get(k, 0) + v
        for side, runs in sides.items():
            k = sum(ok for ok, _ in runs)
            lo, hi = wilson_interval(k, len(runs))
            times = [t for ok, t in runs if ok]
            mean = sum(times) / len(times) if times else float("nan")
            extra = ", ".join(f"{a} {b}" for a, b in fs.items() if b) if side != "in-process" \
                else "—"
            print(f"| {actuation} | {side} | {k}/{len(runs)} ({100 * lo:.0f}–{100 * hi:.0f} %) | "
                  f"{mean:.1f} s | {extra} |")


if __name__ == "__main__":
    main()

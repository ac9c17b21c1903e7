"""Speed of the motion layer, with Ruckig measured in the same run as the reference.

    PYTHONPATH=. python benchmarks/bench_motion.py [--cases N]

Prints
* ``p2p_duration`` throughput on 1e6 distances (elements/s; the cost matrix's inner loop);
* ``plan()`` per call, median and p99: the Python wrapper (validation, kernel, Trajectory),
  and the compiled ``plan_kernel`` called from an njit loop (what the 1 ms control loop pays);
* Ruckig's ``calculate`` per call (Python binding) on the same states, and the ratios.

Timings are wall-clock on a shared machine: expect noise of some 10 %.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from numba import njit

from linesim.config import RobotLimits
from linesim.motion import p2p_duration, plan, plan_kernel


def _cases(n: int, rng: np.random.Generator, v_max: float, a_max: float):
    x0 = rng.uniform(-1.0, 1.0, n)
    xt = rng.uniform(-1.0, 1.0, n)
    v0 = rng.uniform(-v_max, v_max, n) * (rng.random(n) < 0.8)
    a0 = rng.uniform(-a_max, a_max, n) * (rng.random(n) < 0.8)
    return x0, v0, a0, xt


@njit(cache=True)
def _kernel_repeat(x0, v0, a0, xt, v_max, a_max, j_max, reps):
    jerks = np.zeros(7)
    durations = np.zeros(7)
    acc = 0.0
    for _ in range(reps):
        plan_kernel(x0, v0, a0, xt, v_max, a_max, j_max, jerks, durations)
        acc += durations[0]
    return acc


def _stats(samples_s: np.ndarray) -> tuple[float, float]:
    return float(np.median(samples_s)), float(np.percentile(samples_s, 99))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=5000, help="random states per measurement")
    parser.add_argument("--reps", type=int, default=50, help="kernel repetitions per state")
    args = parser.parse_args()
    lim = RobotLimits().x  # thesis x-axis limits (Symbols chapter / chapter 6)
    v_max, a_max, j_max = lim.as_tuple()
    rng = np.random.default_rng(2026)
    print(f"limits: v_max={v_max} m/s, a_max={a_max} m/s^2, j_max={j_max} m/s^3")

    # p2p_duration throughput
    d = rng.uniform(-2.0, 2.0, 1_000_000)
    p2p_duration(d[:10], v_max, a_max, j_max)  # compile
    runs = []
    for _ in range(7):
        t0 = time.perf_counter()
        p2p_duration(d, v_max, a_max, j_max)
        runs.append(time.perf_counter() - t0)
    best, med = min(runs), float(np.median(runs))
    print(f"p2p_duration: 1e6 elements in {med * 1e3:.2f} ms median ({best * 1e3:.2f} ms best)"
          f" -> {d.size / med:.3g} elements/s")

    x0, v0, a0, xt = _cases(args.cases, rng, v_max, a_max)

    # plan(): Python wrapper
    plan(0.0, 0.0, 0.0, 1.0, v_max, a_max, j_max)
    py = np.empty(args.cases)
    for i in range(args.cases):
        t0 = time.perf_counter()
        plan(x0[i], v0[i], a0[i], xt[i], v_max, a_max, j_max)
        py[i] = time.perf_counter() - t0
    py_med, py_p99 = _stats(py)

    # plan_kernel in a compiled loop: per state, the mean of `reps` calls
    _kernel_repeat(0.0, 0.0, 0.0, 1.0, v_max, a_max, j_max, 1)
    kern = np.empty(args.cases)
    for i in range(args.cases):
        t0 = time.perf_counter()
        _kernel_repeat(x0[i], v0[i], a0[i], xt[i], v_max, a_max, j_max, args.reps)
        kern[i] = (time.perf_counter() - t0) / args.reps
    k_med, k_p99 = _stats(kern)

    # Ruckig, same states
    try:
        import ruckig
    except ImportError:  # pragma: no cover - ruckig is in the bench/test extras
        ruckig = None
    print(f"plan() Python wrapper: median {py_med * 1e6:.2f} us, p99 {py_p99 * 1e6:.2f} us "
          f"({args.cases} random states)")
    print(f"plan_kernel in njit loop: median {k_med * 1e6:.3f} us, p99 {k_p99 * 1e6:.3f} us "
          f"(mean of {args.reps} calls per state)")
    if ruckig is None:
        print("ruckig not installed: no reference")
        return
    otg = ruckig.Ruckig(1)
    traj = ruckig.Trajectory(1)
    inputs = []
    for i in range(args.cases):
        inp = ruckig.InputParameter(1)
        inp.current_position = [x0[i]]
        inp.current_velocity = [v0[i]]
        inp.current_acceleration = [a0[i]]
        inp.target_position = [xt[i]]
        inp.target_velocity = [0.0]
        inp.target_acceleration = [0.0]
        inp.max_velocity = [v_max]
        inp.max_acceleration = [a_max]
        inp.max_jerk = [j_max]
        inputs.append(inp)
    rk = np.empty(args.cases)
    for i, inp in enumerate(inputs):
        t0 = time.perf_counter()
        otg.calculate(inp, traj)
        rk[i] = time.perf_counter() - t0
    r_med, r_p99 = _stats(rk)
    print(f"ruckig {ruckig.__version__ if hasattr(ruckig, '__version__') else ''} calculate "
          f"(Python binding): median {r_med * 1e6:.2f} us, p99 {r_p99 * 1e6:.2f} us")
    print(f"ratio plan() wrapper / ruckig: median {py_med / r_med:.2f}, p99 {py_p99 / r_p99:.2f}")
    print(f"ratio plan_kernel / ruckig:    median {k_med / r_med:.3f}, p99 {k_p99 / r_p99:.3f}")


if __name__ == "__main__":
    main()

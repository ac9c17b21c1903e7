"""Speed and fidelity figures of the positioning sub-simulation (linesim.control).

Prints, for the three modes of 5.2.1 (table 1 alone, table 2 alone, coupled):

* integration steps per second of the compiled 1 ms loop (kernel only, and through the
  Python entry point :func:`simulate_positioning`), mean, 99th percentile and worst time
  per action (the worst is dominated by scheduler noise on a shared machine);
* the time per action of the ``kinematic`` fidelity for comparison;
* over a typical panel program (a 2 m panel with twelve patch positions and the two
  handover positions, as in Figure 3.9 / 6.4), how much longer the dynamic actions take
  than the ideal trajectory time and than trajectory time + settling (the kinematic
  fidelity).

Run:  PYTHONPATH=$PWD python benchmarks/bench_control.py [--actions N] [--seed S]

Timings are wall-clock on a shared machine; treat them as indicative.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from linesim.config.control import ControlParams
from linesim.control import _kernel as K
from linesim.control import simulate_positioning
from linesim.control._params import RESULT, TRACE
from linesim.control.positioning import _action_inputs


def _moves(rng: np.random.Generator, mode: str, n: int) -> list[tuple]:
    """Typical moves of a patch program: a few cm to 1 m in x, up to 0.4 m in y."""
    out = []
    for _ in range(n):
        length = rng.uniform(1.0, 3.0)
        if mode == "table1":
            lo, hi = -0.3, min(length - 0.2, 0.8)
        elif mode == "table2":
            lo, hi = 0.2, length + 0.3
        else:
            lo, hi = 0.4, length - 0.4
        xs = rng.uniform(lo, hi)
        xg = float(np.clip(xs + rng.choice([-1, 1]) * 10 ** rng.uniform(-2, 0), lo, hi))
        ys, yg = rng.uniform(0.0, 0.5, 2)
        out.append(((xs, ys), (xg, yg), rng.uniform(4, 20), length))
    return out


def _kernel_args(mode: str, params: ControlParams, start, goal, mass: float, length: float):
    """The kernel's settings and action records of one move, nominal draws (no rng)."""
    return _action_inputs(mode, start[0], start[1], goal[0], goal[1], mass, length, params,
                          None)


def bench_modes(n: int, seed: int) -> None:
    params = ControlParams()
    simulate_positioning("coupled", (1.0, 0.1), (1.2, 0.2))  # compile
    print(f"{'mode':8s} {'kernel steps/s':>15s} {'entry steps/s':>14s} {'mean/action':>12s} "
          f"{'p99/action':>11s} {'worst/action':>13s} {'mean steps':>11s} "
          f"{'kinematic/action':>17s}")
    for mode in ("table1", "table2", "coupled"):
        rng = np.random.default_rng(seed)
        moves = _moves(rng, mode, n)
        # kernel only
        out = np.zeros(1, RESULT)
        trace = np.empty(1, TRACE)
        steps = 0
        args = [_kernel_args(mode, params, s, g, m, L) for (s, g, m, L) in moves]
        t0 = time.perf_counter()
        for settings, action in args:
            K.run_action(settings, action, False, trace, out)
            steps += int(out[0]["steps"])
        t_kernel = time.perf_counter() - t0
        # through the entry point, with per-action random draws
        per = []
        steps_e = 0
        for (s, g, m, L) in moves:
            t1 = time.perf_counter()
            r = simulate_positioning(mode, s, g, panel_mass=m, panel_length=L, params=params,
                                     rng=rng)
            per.append(time.perf_counter() - t1)
            steps_e += r.steps
        t0 = time.perf_counter()
        for (s, g, m, L) in moves:
            simulate_positioning(mode, s, g, panel_mass=m, panel_length=L, params=params,
                                 fidelity="kinematic")
        t_kin = time.perf_counter() - t0
        print(f"{mode:8s} {steps / t_kernel:15.3e} {steps_e / sum(per):14.3e} "
              f"{1e3 * np.mean(per):9.3f} ms {1e3 * np.percentile(per, 99):8.3f} ms "
              f"{1e3 * np.max(per):10.3f} ms "
              f"{steps_e / n:11.0f} {1e6 * t_kin / n:14.1f} us")


def typical_program(seed: int, programs: int) -> None:
    """Dynamic vs ideal over panel programs like Figure 3.9: a 2 m panel, 12 patches."""
    params = ControlParams()
    length = 2.0
    x_ho = 0.375  # handover positions x_ho and L - x_ho (5.1, Figure 3.9)
    rng = np.random.default_rng(seed)
    tot = {"dyn": 0.0, "traj": 0.0, "kin": 0.0, "updates": 0, "actions": 0}
    for _ in range(programs):
        xs = np.sort(rng.uniform(0.05, length - 0.05, 12))
        ys = rng.uniform(0.02, 0.45, 12)
        pts = [(float(x), float(y)) for x, y in zip(xs, ys, strict=True)]
        # program: patches below x_ho by table 1, handover 1, coupled up to L - x_ho,
        # handover 2, the rest by table 2 (5.1)
        prog: list[tuple[str, tuple[float, float]]] = []
        pos = (pts[0][0], 0.25)
        for x, y in pts:
            if x < x_ho:
                prog.append(("table1", (x, y)))
        y_last = prog[-1][1][1] if prog else 0.25
        prog.append(("table1", (x_ho, y_last)))
        for x, y in pts:
            if x_ho <= x <= length - x_ho:
                prog.append(("coupled", (x, y)))
        y_last = prog[-1][1][1]
        prog.append(("coupled", (length - x_ho, y_last)))
        for x, y in pts:
            if x > length - x_ho:
                prog.append(("table2", (x, y)))
        for mode, target in prog:
            r = simulate_positioning(mode, pos, target, panel_length=length, params=params,
                                     rng=rng)
            k = simulate_positioning(mode, pos, target, params=params, fidelity="kinematic")
            tot["dyn"] += r.duration
            tot["traj"] += k.trajectory_time
            tot["kin"] += k.duration
            tot["updates"] += r.updates
            tot["actions"] += 1
            pos = target
    n = tot["actions"]
    print(f"\ntypical program ({programs} programs of a 2 m panel, 12 patches + 2 handovers, "
          f"{n} actions):")
    print(f"  ideal trajectory time      {tot['traj'] / n * 1e3:8.1f} ms per action")
    print(f"  kinematic (traj + settle)  {tot['kin'] / n * 1e3:8.1f} ms per action")
    print(f"  dynamic                    {tot['dyn'] / n * 1e3:8.1f} ms per action, "
          f"{tot['updates'] / n:.2f} updates per action")
    print(f"  dynamic / ideal trajectory {tot['dyn'] / tot['traj']:8.3f}")
    print(f"  dynamic / kinematic        {tot['dyn'] / tot['kin']:8.3f}")
    print(f"  dynamic - kinematic        {(tot['dyn'] - tot['kin']) / n * 1e3:8.1f} ms per action "
          "(camera confirmation wait, updates, tracking)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--actions", type=int, default=500)
    ap.add_argument("--programs", type=int, default=20)
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args()
    bench_modes(a.actions, a.seed)
    typical_program(a.seed, a.programs)


if __name__ == "__main__":
    main()

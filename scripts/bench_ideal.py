#!/usr/bin/env python3
"""Seconds per walking step: ideal engine (compiled, Fortran, solve_ivp reference) next to MuJoCo in the loop.

All runs walk the default gait from its post-impact state in this one process, each
the best of ``--repeat`` repetitions taken round-robin across the runs (the machine
may be shared; the load average is printed).  Ideal runs use the engine's defaults (rtol = atol = 1e-9, 1 ms
samples); MuJoCo runs record their trajectory like the ideal ones, at the matched
contact (the MJCF's 0.2 ms timestep, 1 kHz control) and at MuJoCo's default 2 ms
timestep (control every physics step, 500 Hz).

Usage: .venv/bin/python scripts/bench_ideal.py [--steps 10] [--repeat 3]
"""

from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_v] = "1"

import argparse  # noqa: E402

import math  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a checkout without installing


def _best(fn, repeat: int) -> tuple[float, float, object]:
    """(best wall [s], CPU of that repetition [s], result): CPU time is less sensitive to a shared machine."""
    best, cpu, out = math.inf, math.inf, None
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        out = fn()
        wall = time.perf_counter() - t0
        if wall < best:
            best, cpu = wall, time.process_time() - c0
    return best, cpu, out


def _interleaved(runs, repeat: int) -> list:
    """(name, best wall, its CPU, result) per run, repetitions taken round-robin so that a change of the
    machine's load hits every run alike."""
    best = {name: (math.inf, math.inf, None) for name, _ in runs}
    for _ in range(repeat):
        for name, fn in runs:
            wall, cpu, out = _best(fn, 1)
            if wall < best[name][0]:
                best[name] = (wall, cpu, out)
    return [(name, *best[name]) for name, _ in runs]


def _per_call(fn, n: int = 3000) -> float:
    """Least CPU seconds of one call of fn over 5 batches of n (CPU time: less sensitive to a shared machine)."""
    out = []
    for _ in range(5):
        t0 = time.process_time()
        for _ in range(n):
            fn()
        out.append((time.process_time() - t0) / n)
    return min(out)


def _counted(inner):
    """A controller with ``inner``'s law that counts the law's evaluations (``.n``)."""
    from walker_mj.control.base import Controller
    from walker_mj.sim.ideal import scalar_law

    class Counted(Controller):
        n = 0

        def torque(self, q, dq):
            return inner.torque(q, dq)

        def scalar(self):
            law = scalar_law(inner)

            def counted(*state):
                self.n += 1
                return law(*state)

            return counted

    return Counted()


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=10, help="walking steps per run (default 10)")
    ap.add_argument("--repeat", type=int, default=3, help="repetitions, best taken (default 3)")
    ap.add_argument("--basin", action="store_true", help="also time the 9 x 9 ideal basin")
    args = ap.parse_args(argv)
    if args.steps < 1 or args.repeat < 1:
        print("bench_ideal: error: --steps and --repeat must be >= 1", file=sys.stderr)
        return 2

    from walker_mj.gait.gaitfile import default_gait
    from walker_mj.sim import compiled

    if not compiled.available():
        print(f"bench_ideal: error: the compiled kernel is not available: {compiled.unavailable()}", file=sys.stderr)
        return 2
    gait = default_gait()
    print(f"load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    _engines(gait, args.steps, args.repeat)
    _law_cost(gait)
    if args.basin:
        _basin(gait)
    print(f"load average after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    return 0


def _runs(gait, n: int):
    """(ideal(method), mujoco(timestep, control_dt)): factories of n-step walks of the gait."""
    from walker_mj.control.hzd import HZDController
    from walker_mj.model.three_link import ThreeLinkModel
    from walker_mj.sim.ideal import simulate_ideal
    from walker_mj.sim.mujoco_model import MujocoWalker
    from walker_mj.sim.mujoco_settings import default_settings
    from walker_mj.sim.mujoco_sim import MujocoOptions, run_mujoco

    model = ThreeLinkModel(gait.params)
    q0, dq0 = gait.post_impact_state()

    def ideal(method: str):
        return lambda: simulate_ideal(model, HZDController(model, gait.vc), q0, dq0, n, method=method)

    def mujoco(timestep: float | None, control_dt: float):
        st = default_settings().replace(control_dt=control_dt, **({} if timestep is None else {"timestep": timestep}))
        walker = MujocoWalker(gait.params, settings=st)
        return lambda: run_mujoco(
            walker, HZDController(ThreeLinkModel(gait.params), gait.vc), q0, dq0, n, MujocoOptions()
        )

    return ideal, mujoco


def _engines(gait, n: int, repeat: int) -> None:
    """Seconds per step of the three ideal paths and MuJoCo at 0.2 ms and 2 ms, their ratios, the agreement."""
    ideal, mujoco = _runs(gait, n)
    t_jit = time.perf_counter()
    ideal("compiled")()  # warm-up: imports, numba's compile or its cache
    t_jit = time.perf_counter() - t_jit
    ideal("dop853")()
    rows = _interleaved(
        [
            ("ideal, compiled kernel (numba; new)", ideal("compiled")),
            ("ideal, DOP853 Fortran + scalar closed form", ideal("dop853")),
            ("ideal, solve_ivp DOP853 + numpy (reference)", ideal("solve_ivp")),
            ("MuJoCo in the loop, 0.2 ms (matched contact)", mujoco(None, 1e-3)),
            ("MuJoCo in the loop, 2 ms (MuJoCo's default)", mujoco(0.002, 0.002)),
        ],
        repeat,
    )
    per, cpu = {}, {}
    print(f"first compiled run (numba compile, or load of its cache): {t_jit:.2f} s")
    print(f"\n{'run':<52} {'status':>7} {'steps':>5} {'wall s/step':>11} {'CPU s/step':>10}")
    for name, sec, csec, run in rows:
        per[name], cpu[name] = sec / max(run.n_steps, 1), csec / max(run.n_steps, 1)
        print(f"{name:<52} {run.status:>7} {run.n_steps:>5} {per[name]:11.4f} {cpu[name]:10.4f}")
    new, fort, ref, mj02, mj2 = (per[r[0]] for r in rows)
    cnew, cfort, cref, cmj02, cmj2 = (cpu[r[0]] for r in rows)
    print("\nratios (same run; wall, CPU):")
    print(f"  solve_ivp reference / compiled         {ref / new:6.2f}x {cref / cnew:6.2f}x")
    print(f"  Fortran DOP853 path / compiled         {fort / new:6.2f}x {cfort / cnew:6.2f}x")
    print(f"  MuJoCo 0.2 ms / compiled               {mj02 / new:6.2f}x {cmj02 / cnew:6.2f}x   (target >= 5)")
    print(f"  MuJoCo 2 ms / compiled                 {mj2 / new:6.2f}x {cmj2 / cnew:6.2f}x")
    print(f"  MuJoCo 0.2 ms / Fortran DOP853 path    {mj02 / fort:6.2f}x {cmj02 / cfort:6.2f}x")
    print(f"  MuJoCo 0.2 ms / solve_ivp reference    {mj02 / ref:6.2f}x {cmj02 / cref:6.2f}x")
    a, b = ideal("compiled")(), ideal("solve_ivp")()
    dz = max(
        max(abs(x - y) for x, y in zip(sa.q_minus + sa.dq_minus, sb.q_minus + sb.dq_minus))
        for sa, sb in zip(a.steps, b.steps)
    )
    print(f"  compiled against solve_ivp, {n} steps: largest pre-impact state difference {dz:.1e}")


def _law_cost(gait) -> None:
    """Law evaluations per step on the Fortran path, and the CPU time of one law and one plant call."""
    from walker_mj.control.hzd import HZDController
    from walker_mj.model.three_link import ThreeLinkModel
    from walker_mj.sim.ideal import scalar_law, simulate_ideal
    from walker_mj.sim.scalar_plant import ScalarPlant

    model = ThreeLinkModel(gait.params)
    q0, dq0 = gait.post_impact_state()
    counted = _counted(HZDController(model, gait.vc))
    simulate_ideal(model, counted, q0, dq0, 1, method="dop853")
    law, plant = scalar_law(HZDController(model, gait.vc)), ScalarPlant(model)
    state = [float(v) for v in (*q0, *dq0)]  # the engine calls the law on Python floats
    t_law = _per_call(lambda: law(*state))
    t_plant = _per_call(lambda: plant.accel(*state, 1.0, 2.0))
    print(
        f"  control-law evaluations in one step of the Fortran path (integration and 1 ms samples): {counted.n}; "
        f"one law call {1e6 * t_law:.1f} us CPU, one plant call {1e6 * t_plant:.1f} us CPU "
        f"(law x calls = {1e3 * t_law * counted.n:.0f} ms CPU per step)"
    )


def _basin(gait) -> None:
    """The 9 x 9 ideal basin of attraction."""
    from walker_mj.robust.basin import BasinSpec, run_basin

    tb, cb, doc = _best(lambda: run_basin(gait, BasinSpec(n=9, engines=("ideal",)), progress=False, stream=None), 1)
    print(
        f"9 x 9 ideal basin: {tb:.2f} s wall, {cb:.2f} s CPU ({sum(r['steps'] for r in doc['runs'])} steps, "
        f"{100 * doc['summary']['ideal']['fraction_converged']:.0f} % converge)"
    )


if __name__ == "__main__":
    sys.exit(main())

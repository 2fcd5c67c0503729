"""Environment speed on one core: KS CNAB2 substep cost and env steps per second, KS and gyre.

Run: python benchmarks/bench_envs.py   (forces one BLAS/OpenMP thread before numpy is imported)
"""

import argparse
import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import time  # noqa: E402

import numpy as np  # noqa: E402
from common import machine  # noqa: E402

from hypember.envs import make_vec  # noqa: E402
from hypember.envs.ks import KSSolver  # noqa: E402


def best_of(fn, repeats=5):
    """Fastest of ``repeats`` timings of fn() in seconds (least disturbed by the machine)."""
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def substep_us(n, calls):
    solver = KSSolver()
    y = np.random.default_rng(0).normal(0, 1, (n, 64))
    seconds = best_of(lambda: solver.advance(y, 0.0, calls))
    return 1e6 * seconds / (calls * solver.substeps)


def steps_per_s(name, n, steps, **kwargs):
    venv = make_vec(name, n, **kwargs)
    venv.reset(seed=0)
    actions = np.random.default_rng(0).uniform(-1, 1, (n, venv.single_action_space.shape[0]))

    def run():
        for _ in range(steps):
            venv.step(actions)

    return n * steps / best_of(run, 3)


def main():
    argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter).parse_args()
    print(machine())
    one, many = substep_us(1, 200), substep_us(512, 4)
    print(f"KS CNAB2 substep, 1 env:    {one:8.2f} us")
    print(f"KS CNAB2 substep, 512 envs: {many:8.2f} us total, {many / 512:6.3f} us per env")
    print(f"KS   env steps/s, 1 env:         {steps_per_s('ks', 1, 300, burn_in=0.0):10.0f}")
    print(f"KS   env steps/s, 512 batched:   {steps_per_s('ks', 512, 10, burn_in=0.0):10.0f}")
    print(f"gyre env steps/s, 1 env:         {steps_per_s('gyre', 1, 5000, max_steps=10**6):10.0f}")
    print(f"gyre env steps/s, 512 batched:   {steps_per_s('gyre', 512, 500, max_steps=10**6):10.0f}")


if __name__ == "__main__":
    main()

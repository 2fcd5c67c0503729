"""What the benchmarks share: the machine line their outputs start with, the GEMM reference, the
KS-sized batch of an update, and the markdown table of a results file.

A benchmark imports it as `from common import ...`: a script run as `python benchmarks/<name>.py`
has its own folder first on its import path.
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

import torch

from hypember import runtime

OBS_DIM, ACT_DIM = 9, 8  # the KS environment's observation and action sizes


def machine() -> str:
    """One line: the CPU, torch's version and capability, the bf16 matrix units and, where there
    are none, how bf16 runs on this CPU's vector units."""
    units = runtime.cpu_matrix_units()
    line = (f"CPU {runtime.cpu_model()}; torch {torch.__version__}, capability "
            f"{runtime.cpu_capability()}; bf16 matrix units: {units}")
    if units == "none":
        line += ("; bf16 on vector units, " + ("natively (AVX512-BF16 dot products)" if runtime.cpu_bf16_vector()
                 else "in oneDNN's AVX512 kernels" if runtime.native_bf16() else "emulated (slow)"))
    return line


def command(script: str, argv=None) -> str:
    """The command line that ran `script` (benchmarks/<script>), for a results file's first line."""
    return " ".join([f"python benchmarks/{script}", *(argv if argv is not None else sys.argv[1:])])


def gemm_gflops(threads: int = 1, dtype=torch.float32, n: int = 1024, seconds: float = 0.6,
                clock=time.process_time) -> float:
    """GFLOP/s of an n^3 matrix product on `threads` threads: the best of repeated timings over
    `seconds` of `clock` (CPU time by default: on a shared machine it is far less disturbed by
    other jobs than wall time)."""
    old = torch.get_num_threads()
    torch.set_num_threads(threads)
    try:
        a, b = torch.randn(n, n, dtype=dtype), torch.randn(n, n, dtype=dtype)
        for _ in range(3):
            a @ b
        best, end = 0.0, clock() + seconds
        while clock() < end:
            t = clock()
            for _ in range(4):
                a @ b
            best = max(best, 4 * 2 * n ** 3 / (clock() - t))
        return best / 1e9
    finally:
        torch.set_num_threads(old)


def make_batch(b: int, seed: int = 0) -> dict:
    """A replay batch of `b` random transitions of the KS environment's sizes."""
    g = torch.Generator().manual_seed(seed)
    return {"obs": torch.randn(b, OBS_DIM, generator=g),
            "action": torch.rand(b, ACT_DIM, generator=g) * 2 - 1,
            "reward": torch.randn(b, generator=g),
            "next_obs": torch.randn(b, OBS_DIM, generator=g),
            "terminated": torch.zeros(b)}


class Table:
    """A markdown table whose rows are printed as they come (a long run shows its progress) and
    written, under its preamble lines and above any closing ones, by `write`."""

    def __init__(self, columns: list[str], preamble: list[str] = ()):
        self.lines = [*preamble, "| " + " | ".join(columns) + " |", "|---" * len(columns) + "|"]

    def add(self, *cells) -> None:
        self.lines.append("| " + " | ".join(str(c) for c in cells) + " |")
        print(self.lines[-1], flush=True)

    def write(self, path, closing: list[str] = ()) -> Path:
        path = Path(path)
        path.write_text("\n".join([*self.lines, *closing]) + "\n")
        return path

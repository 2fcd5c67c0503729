"""The machine: device, precision, threads, allocator, compiler, and the CPU that the cubes record.

Nothing here changes what is computed, only where and how fast: an agent calls `prepare` once at
construction, a job `tune_allocator`; `hypember.cube` records the CPU probes in every file's provenance, because results
are bit-identical per CPU kind (another CPU rounds differently from the first update on).
"""
from __future__ import annotations

import functools
import os
import platform
import shutil
import sys
import warnings
from pathlib import Path

import torch


def resolve_device(device: str) -> torch.device:
    """"auto" -> CUDA where present, else the CPU; "cuda" without a CUDA device is an error."""
    if device == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    if device == "cuda" and not torch.cuda.is_available():
        raise ValueError("hyperparameter 'device' is 'cuda' but no CUDA device is available")
    return torch.device(device)


def prepare(device: str, precision: str, threads: int | None, who: str) -> torch.device:
    """Set torch's thread count (None: leave it), resolve `device`, and warn where bf16 `precision`
    would be emulated; returns the device. `who` names the caller in the warning."""
    if threads is not None:
        torch.set_num_threads(threads)
    resolved = resolve_device(device)
    if precision == "bf16" and resolved.type == "cpu" and not native_bf16():
        warnings.warn(f"{who}: precision bf16 on a CPU without oneDNN bf16 kernels "
                      f"(capability {torch.backends.cpu.get_cpu_capability()}): its matrix "
                      "products are emulated, 12-25x slower than fp32 on the CPU measured "
                      "(docs/performance.md); runtime.precision fp32 is faster here", stacklevel=3)
    return resolved


def native_bf16() -> bool:
    """Whether oneDNN has bf16 kernels for this CPU (AVX512 or better: AVX512-BF16 and AMX run
    bf16 natively, plain AVX512 converts in its kernels); without them bf16 is emulated."""
    return bool(torch.ops.mkldnn._is_mkldnn_bf16_supported())


def cpp_compiler() -> str | None:
    """The C++ compiler inductor would use on the CPU, if there is one."""
    return os.environ.get("CXX") or shutil.which("g++") or shutil.which("clang++")


_ALLOCATOR_TUNED = False


def tune_allocator() -> bool:
    """Keep freed memory in glibc's heap (no mmap/munmap per tensor up to 32 MB, no trimming).

    The ensembles allocate many 1-30 MB activations per update; by default glibc maps and unmaps
    each one, and every update then pays the page faults of first-touching fresh memory (measured:
    ReLU forward/backward on (5, 256, 256) 2-3x slower, a quick SUNRISE update about 12 % slower).
    Process-wide, once, Linux/glibc only, so opt-in: the pipeline's jobs (`hypember.jobs`) and the
    benchmarks call it, a library user may; set HYPEMBER_NO_MALLOPT=1 to skip it.
    """
    global _ALLOCATOR_TUNED
    if _ALLOCATOR_TUNED:
        return True
    if not sys.platform.startswith("linux") or os.environ.get("HYPEMBER_NO_MALLOPT"):
        return False
    try:
        import ctypes

        libc = ctypes.CDLL("libc.so.6")
        m_trim_threshold, m_mmap_threshold = -1, -3
        ok = libc.mallopt(m_mmap_threshold, 32 * 1024 * 1024) == 1
        ok = ok and libc.mallopt(m_trim_threshold, 1024 * 1024 * 1024) == 1
    except (OSError, AttributeError):
        return False
    _ALLOCATOR_TUNED = ok
    return ok


# ---- the CPU probes that every cube records (and the benchmarks print)
@functools.cache
def cpu_model() -> str:
    """The CPU's model name (/proc/cpuinfo), or the platform's processor string elsewhere."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


@functools.cache
def _cpu_flags() -> frozenset:
    try:
        return frozenset(Path("/proc/cpuinfo").read_text().split())
    except OSError:
        return frozenset()


@functools.cache
def cpu_matrix_units() -> str:
    """The CPU's bf16 matrix units as /proc/cpuinfo names them ("amx_bf16"), else "none"."""
    if "amx_bf16" in _cpu_flags() or torch.cpu._is_amx_tile_supported():
        return "amx_bf16"
    return "none"


def cpu_bf16_vector() -> bool:
    """Whether the CPU has bf16 dot-product vector instructions (AVX512-BF16), which oneDNN uses
    where there are no matrix units."""
    return "avx512_bf16" in _cpu_flags()


def cpu_capability() -> str:
    """The vector instruction set torch's CPU kernels were chosen for ("AVX2", "AVX512", ...)."""
    return str(torch.backends.cpu.get_cpu_capability())

"""Run a job notebook with papermill, as every rule does:

    python -m hypember.run_notebook NOTEBOOK EXECUTED PARAMETERS_YAML

The same as `papermill NOTEBOOK EXECUTED -k python3 --cwd . --log-output --no-progress-bar -y
PARAMETERS_YAML`, except that the kernel is stopped at once after the last cell instead of
asked to shut down: the graceful shutdown of a kernel that has imported torch costs about 1.5 s,
a sixth of a smoke job. Nothing is lost by it, as every job writes its results (atomically)
inside its cells and papermill has the last cell's outputs before it stops the kernel.
"""
from __future__ import annotations

import logging
import sys
import traceback

import nbclient
import papermill
import yaml
from papermill.cli import NoDatesSafeLoader


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 3:
        print(__doc__, file=sys.stderr)
        return 2
    notebook, executed, parameters = args
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    try:
        papermill.execute_notebook(
            notebook, executed, parameters=yaml.load(parameters, Loader=NoDatesSafeLoader) or {},
            kernel_name="python3", cwd=".", log_output=True, progress_bar=False,
            shutdown_kernel="immediate")
    except nbclient.exceptions.DeadKernelError:  # as papermill's command line reports it
        traceback.print_exc()
        return 138
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Run a job notebook with papermill, as every rule does:

    python -m hypember.run_notebook NOTEBOOK EXECUTED PARAMETERS_YAML

The same as `papermill NOTEBOOK EXECUTED -k python3 --cwd . --log-output --no-progress-bar -y
PARAMETERS_YAML`, except that once every cell has run (or one has failed) the kernel is stopped
at once instead of asked to shut down: the graceful shutdown of a kernel that has imported torch
costs about 1.5 s, a sixth of a smoke job. Nothing is lost by it: papermill has the last cell's
outputs before it stops the kernel, and every job has written its results (atomically) inside its
cells. An interrupted run (Ctrl-C, a scheduler's SIGINT) keeps the graceful shutdown, which gives
the kernel the time to remove its temporary files.
"""
from __future__ import annotations

import logging
import os
import sys
import traceback

import nbclient
import papermill
import yaml
from papermill.clientwrap import PapermillNotebookClient
from papermill.engines import NBClientEngine, logger, papermill_engines
from papermill.iorw import NoDatesSafeLoader

ENGINE = "hypember"


class _StopWhenDone(PapermillNotebookClient):
    def papermill_execute_cells(self):
        super().papermill_execute_cells()  # returns after the last cell or the first failed one
        self.shutdown_kernel = "immediate"  # read by nbclient's clean-up, which follows


class _Engine(NBClientEngine):
    """papermill's nbclient engine with the client above."""

    @classmethod
    def execute_managed_notebook(cls, nb_man, kernel_name, log_output=False, stdout_file=None,
                                 stderr_file=None, start_timeout=60, execution_timeout=None, **kwargs):
        kwargs.pop("input_path", None)
        return _StopWhenDone(nb_man, kernel_name=kernel_name, log=logger, log_output=log_output,
                             stdout_file=stdout_file, stderr_file=stderr_file,
                             startup_timeout=start_timeout, timeout=execution_timeout, **kwargs).execute()


papermill_engines.register(ENGINE, _Engine)


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 3:
        print(__doc__, file=sys.stderr)
        return 2
    notebook, executed, parameters = args
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    os.environ.setdefault("PYDEVD_DISABLE_FILE_VALIDATION", "1")  # as papermill's command line
    try:
        papermill.execute_notebook(
            notebook, executed, parameters=yaml.load(parameters, Loader=NoDatesSafeLoader) or {},
            engine_name=ENGINE, kernel_name="python3", cwd=".", log_output=True, progress_bar=False)
    except nbclient.exceptions.DeadKernelError:  # as papermill's command line reports it
        traceback.print_exc()
        return 138
    return 0


if __name__ == "__main__":
    sys.exit(main())

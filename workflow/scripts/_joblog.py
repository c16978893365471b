"""The log of a Snakemake script job: everything the job writes to stderr, and its error with the traceback.

Usage at the end of a workflow script::

    if __name__ == "__main__":
        from _joblog import run_job
        run_job(main, snakemake)

:func:`run_logged` opens ``snakemake.log[0]``, sends ``sys.stderr`` there
(warnings included), calls ``main(snakemake, log)`` and, if it raises, writes
the full traceback to the log before re-raising, so that the log Snakemake
points to ends with the error.  Nothing here imports sandsim, so an import
error of the package is logged too.

After ``main`` returns, every output is written and closed, so :func:`run_job`
ends the process with :func:`os._exit` once the streams are flushed: the interpreter's own
teardown of numba, xarray and HDF5 costs about 0.1 s a job and writes nothing.
A job that fails exits the normal way, with its traceback.
"""

import os
import sys
import traceback


def run_job(main, smk, *args, **kwargs):
    """:func:`run_logged`, then, on success, the end of the process (see the module's docstring)."""
    run_logged(main, smk, *args, **kwargs)
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(0)


def run_logged(main, smk, *args, **kwargs):
    """``main(smk, log, *args, **kwargs)`` with stderr in the job's log and any error's traceback at its end."""
    log_path = smk.log[0] if len(smk.log) else None
    if log_path is None:
        return main(smk, sys.stderr, *args, **kwargs)
    with open(log_path, "w") as log:
        saved = sys.stderr
        sys.stderr = log
        try:
            return main(smk, log, *args, **kwargs)
        except BaseException as exc:
            if not (isinstance(exc, SystemExit) and exc.code in (None, 0)):
                log.write(f"\nerror in {getattr(smk, 'rule', 'the job')}: the traceback follows\n")
                traceback.print_exc(file=log)
                log.flush()
            raise
        finally:
            sys.stderr = saved

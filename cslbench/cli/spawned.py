"""What a process spawned from the command does first: ignore SIGINT.

A local Dask worker, spawned, runs the command's main module (the console script, or the
package's, ``python -m cslbench``) as ``__mp_main__`` before NumPy and distributed; that module
imports this one first.  A Ctrl-C reaches the whole process group, a worker still starting
included, which printed a KeyboardInterrupt traceback; ignored from here it prints none, and
the command's own process stops the runs.  (In the command's own process multiprocessing names
``__main__`` ``__mp_main__`` too.)  ``jobs.worker_setup`` ignores it as well once a worker
runs, for the workers of a user's own script.  Python's own start-up, before any module of the
command, stays open to a Ctrl-C: a traceback there is rare and harmless.
"""

import sys

if sys.modules.get("__mp_main__") not in (None, sys.modules.get("__main__")):
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)

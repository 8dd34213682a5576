"""Running many independent tasks: on Dask (a local cluster or an existing one) or in this process.

:func:`walker_mj.runner.tasks.run_tasks` is the entry point; :mod:`walker_mj.runner.cluster`
opens the Dask client; :mod:`walker_mj.runner.journal` streams finished results to disk.
"""

"""The study: its plan of jobs, running them (serially, on a process pool or Dask), the
reproduction pipeline and its summary. Import the modules (forcehet.study.plan, ...)."""

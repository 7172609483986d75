"""Parameter sweeps: the grid, one row's evaluation, the chunked (local or Dask) run, the result store and the
sweep plots."""

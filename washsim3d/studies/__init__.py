"""Studies: a scenario run into a run directory, sweeps (local or Dask), the controller
comparison, the SDOF validation, modes, unbalance estimation, bench and step study, and
the metrics every one of them reports."""

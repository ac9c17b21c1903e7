"""What-if sweeps and replications on Dask."""

"""Robustness: Egeland's analysis of the linearised loop, regions, Monte Carlo, sweeps on Dask, plots."""

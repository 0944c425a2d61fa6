"""Searching and scanning parameter space: calibration against the paper's claims
(``calibrate``) and parameter sweeps with regime classification (``sweep``)."""

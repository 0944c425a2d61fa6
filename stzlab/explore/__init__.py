"""Searching and scanning parameter space: the staged calibration against the paper's claims
(``calibrate``: targets and evaluation; ``stages``: the search; ``calibration_log``: its log)
and parameter sweeps with regime classification (``sweep``)."""

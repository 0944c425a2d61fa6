"""Fitting models to records with lmfit: velocity-step windows (``steps``), rate-and-state
fits of velocity steps (``rsf``), STZ fits of stick-slip records (``stz``) and the one result
type of every fit, :class:`~stzlab.fitting.result.FitResult` (``result``)."""

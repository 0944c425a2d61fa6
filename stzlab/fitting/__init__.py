"""Fitting models to records with lmfit: velocity-step windows (``steps``), rate-and-state
fits of velocity steps (``rsf``) and STZ fits of stick-slip records (``stz``)."""

"""Constitutive models (pure functions, numba-compilable): STZ (``stz``), chi_hat (``chihat``)."""

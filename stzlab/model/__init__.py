"""Constitutive models (pure functions, numba-compilable): STZ (``stz``), chi_hat (``chihat``),
steady states (``steady``), test problems of the compiled integrator (``testproblems``)."""

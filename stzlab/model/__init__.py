"""Model kernels: plain numeric functions, compiled into the fast path via ``stzlab._kernels``."""

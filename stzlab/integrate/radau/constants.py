"""Constants of the compiled Radau IIA integrator: status codes, method coefficients and
step-size controller settings (Hairer & Wanner, *Solving Ordinary Differential Equations II*,
2nd ed., 1996, §IV.8, as in their code RADAU5). numba freezes module globals into the
compiled code, so these are compile-time constants of :mod:`.core`.
"""

import math

import numpy as np

from stzlab.integrate.contract import Status  # absolute: the test build copies this file

# ------------------------------------------------------------------ status codes
# the values of stzlab.integrate.contract.Status, as plain ints (compile-time constants)
SUCCESS = int(Status.SUCCESS)  #: reached t_end
EVENT_LIMIT = int(Status.EVENT_LIMIT)  #: stopped at the max_events-th event (successful, terminal)
MAX_STEPS = int(Status.MAX_STEPS)  #: max_steps step attempts used before t_end
STEP_TOO_SMALL = int(Status.STEP_TOO_SMALL)  #: step size fell below 10 ulp of t
GUARD = int(Status.GUARD)  #: guard() flagged the state after a step as unphysical
NEWTON_FAIL = int(Status.NEWTON_FAIL)  #: Newton kept failing down to the minimal step
NONFINITE = int(Status.NONFINITE)  #: rhs, Jacobian or event function gave NaN/inf
INVALID_INPUT = int(Status.INVALID_INPUT)  #: inconsistent arguments (sizes, tolerances, t_out, ...)

STATUS_MESSAGES = {
    SUCCESS: "integration reached t_end",
    EVENT_LIMIT: "integration stopped at the last allowed event (max_events reached)",
    MAX_STEPS: "maximum number of steps reached before t_end",
    STEP_TOO_SMALL: "step size became too small (below 10 ulp of t)",
    GUARD: "the model's guard flagged the state as unphysical; t_last/y_last are the last acceptable state",
    NEWTON_FAIL: "Newton iteration failed repeatedly down to the minimal step size",
    NONFINITE: "the right-hand side, Jacobian or event function returned a non-finite value",
    INVALID_INPUT: "invalid arguments (check sizes, tolerances, t_end > t0, sorted t_out in [t0, t_end])",
}

# ------------------------------------------------------------------ method coefficients
EPS = np.finfo(np.float64).eps
SQ6 = math.sqrt(6.0)
C1 = (4.0 - SQ6) / 10.0
C2 = (4.0 + SQ6) / 10.0
C1M1 = C1 - 1.0
C2M1 = C2 - 1.0
C1MC2 = C1 - C2
# embedded error estimate: err = (gamma/h - J)^-1 (f(t0, y0) + sum_i DD_i z_i / h)
DD1 = -(13.0 + 7.0 * SQ6) / 3.0
DD2 = (-13.0 + 7.0 * SQ6) / 3.0
DD3 = -1.0 / 3.0
# eigenvalues of A^-1: gamma (real), alpha +- i beta
_C81, _C9 = 81.0 ** (1.0 / 3.0), 9.0 ** (1.0 / 3.0)
_U1 = (6.0 + _C81 - _C9) / 30.0
_AL = (12.0 - _C81 + _C9) / 60.0
_BE = (_C81 + _C9) * math.sqrt(3.0) / 60.0
GAMMA = 1.0 / _U1
ALPHA = _AL / (_AL * _AL + _BE * _BE)
BETA = _BE / (_AL * _AL + _BE * _BE)
# T with T^-1 A^-1 T = [[gamma, 0, 0], [0, alpha, -beta], [0, beta, alpha]] (T32 = 1, T33 = 0)
T11 = 9.1232394870892942792e-02
T12 = -0.14125529502095420843
T13 = -3.0029194105147424492e-02
T21 = 0.24171793270710701896
T22 = 0.20412935229379993199
T23 = 0.38294211275726193779
T31 = 0.96604818261509293619
TI11 = 4.3255798900631553510
TI12 = 0.33919925181580986954
TI13 = 0.54177053993587487119
TI21 = -4.1787185915519047273
TI22 = -0.32768282076106238708
TI23 = 0.47662355450055045196
TI31 = -0.50287263494578687595
TI32 = 2.5719269498556054292
TI33 = -0.59603920482822492497

# ------------------------------------------------------------------ controller constants
NIT = 7  # max Newton iterations per step
THET = 0.001  # recompute J after a step unless Newton's rate theta <= THET
SAFE = 0.9  # safety factor of the step-size controller
FACL = 5.0  # h_new >= h / FACL
FACR = 0.125  # h_new <= h / FACR
QUOT1 = 1.0  # keep h (and J, LU) when h_new / h in [QUOT1, QUOT2] and theta <= THET
QUOT2 = 1.2
LAST_STRETCH = 1.0001  # take t_end in one step when t + LAST_STRETCH h_new >= t_end
# Newton-limited step memory (our addition to RADAU5): after a Newton failure at step h_f,
# later steps are capped at NL_SAFE h_f, the cap relaxing by NL_GROW per accepted step and
# lifted after NL_STEPS accepted steps without Newton failure. On strongly nonlinear
# problems (the STZ law) the error estimate alone keeps proposing steps that Newton cannot
# solve (fail, halve, grow x8, fail, ...); the cap cut the RHS evaluations of 100 s of STZ
# stick-slip by ~25 % and removed spurious events at rtol 1e-6, while problems whose step
# must grow by decades (Robertson) are freed after NL_STEPS steps.
NL_SAFE = 0.8
NL_GROW = 1.1
NL_STEPS = 10

FAIL_NONE = 0  # cause of the latest rejection, reported when h reaches its floor
FAIL_NEWTON = 1
FAIL_NONFINITE = 2

# indices of the int64 statistics vector returned by radau5
NSTEPS = 0  #: step attempts (accepted + rejected)
NACCEPT = 1  #: accepted steps
NREJECT = 2  #: rejected steps (error test and Newton failures)
NFEV = 3  #: right-hand side evaluations
NJEV = 4  #: Jacobian evaluations
NLU = 5  #: factorisations (each real + complex pair counts once)
N_STATS = 6

"""Compiled steady-state integration loop (numba), one frequency point per call.

Everything that runs per time step lives here: the explicit Runge-Kutta steps (adaptive
Dormand-Prince 5(4) and 8(5,3) and Tsitouras 5(4) with their dense outputs, fixed-step
classical RK4 with cubic Hermite dense output), the right-hand side (the model's compiled kernels
:func:`hslds.model.kernels.polynomial_block_sums` and
:func:`hslds.model.kernels.generalized_sums`, and the inverse mass matrix), the harmonic
excitation, the uniform-phase sampling of the transmitted and
per-isolator forces, the RMS accumulation over whole periods, the stroboscopic map, the
window-to-window convergence test and the period detection.

The physics is never evaluated here except through :mod:`hslds.model.kernels`.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numba.core import types
from numba.extending import intrinsic
from scipy.integrate._ivp import dop853_coefficients as _d853

from ...model import kernels

# ----------------------------------------------------------------- status codes
CONVERGED = 0        #: periodic, successive windows agree within tol_db
NOT_PERIODIC = 1     #: window budget used up, stroboscopic map not periodic
NOT_CONVERGED = 2    #: window budget used up, periodic but windows still drifting
DIVERGED = 3         #: state left the divergence bound or became non-finite
STEP_LIMIT = 4       #: max_steps reached
STEP_TOO_SMALL = 5   #: adaptive step size underflow
NOT_RUN = 6          #: not computed (interrupted before this point's chunk ran)

METHOD_DP5 = 0
METHOD_RK4 = 1
METHOD_TS5 = 2
METHOD_DOP853 = 3
LOG_1E_4 = math.log(1e-4)
#: DOP853's PI step control (alpha = 1/8 - 0.75 beta). Measured on the bench's sweeps:
#: beta 0 rejects 10 % of the steps; 0.02 takes 5-7 % fewer right-hand-side evaluations
#: than 0.04, but its larger steps doubled the error at the hardest points (0.0094 dB
#: against 0.0029 at the basin edge 0.3219 from rest, l_hat 0.667, vertical): 0.04
PI_BETA_8 = 0.04
PI_ALPHA_8 = 0.125 - 0.75 * PI_BETA_8

# counts[] layout
C_STATUS, C_STEPS, C_REJECTED, C_NFEV, C_WINDOWS, C_PERIOD, C_NSAMP, C_NSTROBE, C_GATE = range(9)
N_COUNTS = 9
# info[] layout
(I_TEND, I_HLAST, I_STROBE_DIST, I_RESIDUAL_DB, I_TWIN0, I_SAMPLE_FEV, I_ALIAS_DB, I_TGATE,
 I_GATE_BLOCK) = range(9)
N_INFO = 9

# ------------------------------------------------- contraction gate (counts[C_GATE])
# The transient runs at the uniform tolerance until the stroboscopic state (phase 0 of
# every period) is seen contracting at least at the linearised decay rate, the rate the
# relaxation schedule assumes; only then is the tolerance relaxed (by the schedule of
# relax_transient, and never beyond the motion per period measured since the gate), and
# the relaxed run is kept only if no block grows until the windows converge; otherwise
# the point goes back to the gate's state and runs on at the uniform tolerance, exactly
# as if the gate had never opened (docs/dynamics.md, "The right steady state where the
# raft is bistable"). The strobes are taken in blocks of max(ceil(P / 2),
# GATE_BLOCK_MIN) periods; a block's size is its largest strobe-to-strobe step, each
# component scaled by its running amplitude (at least 1 % of the largest one).
GATE_NEVER = 0        #: uniform tolerance throughout (the gate never opened)
GATE_KEPT = 1         #: relaxed after the gate opened; the contraction held to the end
GATE_ROLLED_BACK = 2  #: the gate opened, the contraction failed: rerun from the gate's
#:                       state at the uniform tolerance (as if it had never opened)
GATE_BLOCK_MIN = 3
#: the gate opens at the end of a block at most GATE_OPEN large (per-period motion at
#: most the amplitude of the orbit) that is the GATE_CONFIRM-th in a row to shrink, each
#: by at least exp(-GATE_RATE rate t_block) (rate: the slowest linearised decay rate);
#: it does not open where fewer than two blocks would remain before the windows. (With
#: two in a row a design off the paper's, l_hat 0.755, H_z 0.423, stalled after the
#: gate and its relaxed run stopped 0.038 dB off: tests/test_bistable.py)
GATE_OPEN = 1.0
GATE_RATE = 1.0
GATE_CONFIRM = 3
#: after the gate the relaxation factor is at most GATE_BUDGET times the smallest block
#: since the gate over rtol (the local error tolerance stays below the motion per
#: period); the gate does not open where that allows less than a factor 2
GATE_BUDGET = 1.0
#: after the gate, a block larger than GATE_GROWTH times the smallest since the gate
#: and than GATE_NOISE rtol (the integration's own noise) is growth, e.g. a trajectory
#: leaving a saddle orbit: rollback
GATE_GROWTH = 4.0
GATE_NOISE = 10.0


def gate_settings(on: bool) -> np.ndarray:
    """The gate's entry of the settings bundle (all zero: no gate)."""
    if not on:
        return np.zeros(6)
    return np.array([GATE_OPEN, GATE_RATE, GATE_BUDGET, GATE_GROWTH, GATE_BLOCK_MIN,
                     GATE_CONFIRM], dtype=float)

# ------------------------------------------------- Dormand-Prince 5(4) tableau
# Dormand & Prince (1980); dense output coefficients as in Hairer, Norsett & Wanner,
# Solving ODEs I (2nd ed.), the same as scipy.integrate.RK45.
_DP_C = np.array([0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0, 1.0])
_DP_A = np.array([
    [0, 0, 0, 0, 0, 0],
    [1 / 5, 0, 0, 0, 0, 0],
    [3 / 40, 9 / 40, 0, 0, 0, 0],
    [44 / 45, -56 / 15, 32 / 9, 0, 0, 0],
    [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729, 0, 0],
    [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656, 0],
    [35 / 384, 0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84],
], dtype=np.float64)
_DP_E = np.array([-71 / 57600, 0, 71 / 16695, -71 / 1920, 17253 / 339200, -22 / 525, 1 / 40])
_DP_P = np.array([
    [1, -8048581381 / 2820520608, 8663915743 / 2820520608, -12715105075 / 11282082432],
    [0, 0, 0, 0],
    [0, 131558114200 / 32700410799, -68118460800 / 10900136933, 87487479700 / 32700410799],
    [0, -1754552775 / 470086768, 14199869525 / 1410260304, -10690763975 / 1880347072],
    [0, 127303824393 / 49829197408, -318862633887 / 49829197408,
     701980252875 / 199316789632],
    [0, -282668133 / 205662961, 2019193451 / 616988883, -1453857185 / 822651844],
    [0, 40617522 / 29380423, -110615467 / 29380423, 69997945 / 29380423],
], dtype=np.float64)


# ------------------------------------------------- Tsitouras 5(4) tableau
# Ch. Tsitouras, Runge-Kutta pairs of order 5(4) satisfying only the first column
# simplifying assumption, Comput. Math. Appl. 62 (2011) 770-775: 7 stages, FSAL, the
# continuous extension of that paper (order 4) expanded in powers of theta. The order
# conditions of all three are checked in tests/test_timeint.py.
_TS_C = np.array([
    0.0, 0.161, 0.327, 0.9, 0.9800255409045097, 1.0, 1.0
])
_TS_A = np.array([
    [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [0.161, 0.0, 0.0, 0.0, 0.0, 0.0],
    [-0.008480655492356989, 0.335480655492357, 0.0, 0.0, 0.0, 0.0],
    [2.8971530571054935, -6.359448489975075, 4.3622954328695815, 0.0, 0.0, 0.0],
    [5.325864828439257, -11.748883564062828, 7.4955393428898365, -0.09249506636175525, 0.0, 0.0],
    [5.86145544294642, -12.92096931784711, 8.159367898576159, -0.071584973281401,
     -0.028269050394068383, 0.0],
    [0.09646076681806523, 0.01, 0.4798896504144996, 1.379008574103742, -3.290069515436081,
     2.324710524099774],
], dtype=np.float64)
_TS_E = np.array([
    0.0017800110522257773, 0.0008164344596567463, -0.007880878010261994, 0.1447110071732629,
    -0.5823571654525552, 0.45808210592918686, -0.015151515151515152
])
_TS_P = np.array([
    [1.0, -2.763706197274826, 2.9132554618219126, -1.0530884977290216],
    [0.0, 0.13169999999999998, -0.2234, 0.1017],
    [0.0, 3.930296236894751, -5.941033872131505, 2.490627285651253],
    [0.0, -12.411077166933676, 30.338188630282318, -16.548102889244902],
    [0.0, 37.50931341651104, -88.1789048947664, 47.37952196281928],
    [0.0, -27.896526289197286, 65.09189467479368, -34.87065786149661],
    [0.0, 1.5, -4.0, 2.5],
], dtype=np.float64)


# ------------------------------------------------- Dormand-Prince 8(5,3) tableau
# Dormand & Prince, Hairer, Norsett & Wanner, Solving ODEs I (2nd ed.), Sec. II.10
# (DOP853): 12 stages, the 8th-order solution, f(t + h, y_new) as stage 12 (the next
# step's stage 0), the 5th- and 3rd-order error estimates combined, and a 7th-order dense
# output from three more stages (13-15) on the steps that are sampled. The coefficients
# are scipy.integrate's (``DOP853``, the reference path of tests/test_flow.py), read
# from it so that both integrate with the same method bit for bit in its coefficients.
_D8_A = np.array(_d853.A, dtype=np.float64)        # (16, 16), row 12 = the weights B
_D8_C = np.array(_d853.C, dtype=np.float64)        # (16,)
_D8_E5 = np.array(_d853.E5, dtype=np.float64)      # (13,)
_D8_E3 = np.array(_d853.E3, dtype=np.float64)      # (13,)
_D8_D = np.array(_d853.D, dtype=np.float64)        # (4, 16) dense output
#: stages: the last one of the step (f at t + h, the next step's stage 0) and the last
#: one of the dense output
N_ST_5, N_ST_8, N_ST_8_DENSE = 6, 12, 15
#: rows of the stage arrays Kq, Kv (the largest method's stages)
N_STAGE_ROWS = 16
#: upper bound on the steps in the sampled windows [periods]. DOP853 steps of half a
#: period there let its 7th-order dense output err by 0.01 dB inside the steps (the
#: paper's raft, l_hat 0.9, vertical force, Omega 0.68-0.70: windows alternating by
#: 0.0014 dB with the phase of the steps, 0.016 dB off); at a quarter period 0.001 dB
H_MAX_SAMPLED = 0.25


def _padded(a, shape):
    out = np.zeros(shape)
    out[tuple(slice(0, n) for n in a.shape)] = a
    return out


#: tableaus stacked by index (0: Dormand-Prince 5(4), 1: Tsitouras, 2: Dormand-Prince
#: 8(5,3)), chosen per method; the 5(4) pairs' error weights and dense output
#: (``_TAB_E``, ``_TAB_P``) only for indices 0, 1
_TAB_C = np.stack([_padded(_DP_C, (16,)), _padded(_TS_C, (16,)), _D8_C])
_TAB_A = np.stack([_padded(_DP_A, (16, 16)), _padded(_TS_A, (16, 16)), _D8_A])
_TAB_E = np.stack([_DP_E, _TS_E])
_TAB_P = np.stack([_DP_P, _TS_P])


def _nonzero_rows(A):
    """Per row of the stage matrices, its non-zero coefficients in order: counts (T, 16),
    columns (T, 16, 16), values (T, 16, 16)."""
    n = np.zeros(A.shape[:2], dtype=np.int64)
    cols = np.zeros(A.shape, dtype=np.int64)
    vals = np.zeros(A.shape)
    for k in range(A.shape[0]):
        for st in range(A.shape[1]):
            js = np.flatnonzero(A[k, st, :st])
            n[k, st] = js.size
            cols[k, st, :js.size] = js
            vals[k, st, :js.size] = A[k, st, js]
    return n, cols, vals


#: the stage sums run over the non-zero coefficients only (DOP853: 50 of the 66 of its
#: stages 1-11): skipping a zero term leaves the sum unchanged, bit for bit
_TAB_NZ_N, _TAB_NZ_J, _TAB_NZ_A = _nonzero_rows(_TAB_A)


@numba.njit(cache=True, inline="always")
def _tableau(method):
    """Index of the tableau of an embedded method (``_TAB_*``)."""
    if method == METHOD_TS5:
        return 1
    return 2 if method == METHOD_DOP853 else 0


@numba.njit(cache=True, inline="always")
def _last_stage(method):
    """Index of the stage at ``t + h`` on the new state (FSAL: the next step's stage 0)."""
    if method == METHOD_RK4:
        return 4
    return N_ST_8 if method == METHOD_DOP853 else N_ST_5


@numba.njit(cache=True, inline="always", error_model="numpy")
def _restoring(q, v, L, B, W, kind, params, damp):
    """``R(q, v) = L (q, v) + kernel(q, v)`` as six scalars (paper Eq. 1 without M q'', F).

    The model kernel runs on the (possibly reduced) lowered arrays; ``L`` (6, 12) holds
    the linear part extracted from the same kernel (zero when the full arrays are used).
    ``R[:3]`` is the total force on the foundation (Eq. 13): the first three columns of
    every ``G_i`` are the identity. With ``W = B``; with ``L, W`` premultiplied by
    ``M^-1`` (:func:`_engine_rhs`) it is ``M^-1 R``.
    """
    r0, r1, r2, r3, r4, r5 = kernels.generalized_sums(q, v, B, W, kind, params, damp)
    for j in range(6):
        x = q[j]
        r0 += L[0, j] * x
        r1 += L[1, j] * x
        r2 += L[2, j] * x
        r3 += L[3, j] * x
        r4 += L[4, j] * x
        r5 += L[5, j] * x
    for j in range(6):
        x = v[j]
        r0 += L[0, 6 + j] * x
        r1 += L[1, 6 + j] * x
        r2 += L[2, 6 + j] * x
        r3 += L[3, 6 + j] * x
        r4 += L[4, 6 + j] * x
        r5 += L[5, 6 + j] * x
    return r0, r1, r2, r3, r4, r5


@numba.njit(cache=True, inline="always", error_model="numpy")
def _accel(c, sn, q, v, At, Bt, Wt, P, fb, Br, Wr, kindr, paramsr, dampr, Fr, Fi, Kv, s):
    """``Kv[s] = M^-1 (F(t) - R(q, v))``, ``F(t) = Re(A e^{i Omega t}) = Ar c - Ai sn``,
    from the arrays of :func:`_engine_rhs` (everything premultiplied by ``M^-1``).

    ``R`` as in :func:`_restoring`: the polynomial block's sums, then the rest of the
    kernel's entries, then the linear part ``A (q, v)`` (``At = A^T``, padded to eight
    columns: with the block's eight sums, two vector registers per column). For the
    paper's raft (no entry left over) this is :func:`_restoring`'s arithmetic, bit for
    bit, with the kernel at half the cost. ``c, sn = cos(Omega t), sin(Omega t)`` come
    from the caller, which evaluates them once per distinct stage time. Inlined into the
    step loop, like the model kernel it calls, and compiled with
    ``error_model="numpy"``: no call that may raise remains on the hot path, so numba
    keeps no reference counting of the array arguments.
    """
    g = kernels.polynomial_block_sums(q, Bt, Wt, P, fb)
    r0, r1, r2, r3, r4, r5 = kernels.generalized_sums(q, v, Br, Wr, kindr, paramsr, dampr)
    g = (g[0] + r0, g[1] + r1, g[2] + r2, g[3] + r3, g[4] + r4, g[5] + r5, g[6], g[7])
    for j in range(6):
        g = kernels.add_row8(g, At, j, q[j])
    for j in range(6):
        g = kernels.add_row8(g, At, 6 + j, v[j])
    # no branch here: a branch in an inlined function that uses an array argument keeps
    # numba's reference counting of that array (two atomic operations per evaluation)
    Kv[s, 0] = Fr[0] * c - Fi[0] * sn - g[0]
    Kv[s, 1] = Fr[1] * c - Fi[1] * sn - g[1]
    Kv[s, 2] = Fr[2] * c - Fi[2] * sn - g[2]
    Kv[s, 3] = Fr[3] * c - Fi[3] * sn - g[3]
    Kv[s, 4] = Fr[4] * c - Fi[4] * sn - g[4]
    Kv[s, 5] = Fr[5] * c - Fi[5] * sn - g[5]


@numba.njit(cache=True, error_model="numpy")
def _engine_rhs(Minv, L, B, kind, params, damp, Ar, Ai):
    """The arrays :func:`_accel` evaluates the right-hand side from, built once per point.

    ``M^-1`` is applied here, once, instead of once per stage (the same products,
    associated differently): to the linear part (``At = (M^-1 L)^T``, (12, 8), columns
    6, 7 zero), to the kernel's accumulation weights (``W[i, a] = M^-1 B[i, a]``: the
    kernel's sums are then ``M^-1`` times the generalized force) and to the excitation
    (``Fr, Fi = M^-1 (Ar, Ai)``). The kernel's entries are split by
    :func:`hslds.model.kernels.polynomial_block`. Returns ``(At, Bt, Wt, P, fb, Br, Wr,
    kindr, paramsr, dampr, Fr, Fi)``, ``fb`` the block's scratch.
    """
    At = np.zeros((12, 8))
    W = np.zeros(B.shape)
    Fr = np.zeros(6)
    Fi = np.zeros(6)
    for r in range(6):
        for c in range(6):
            m = Minv[r, c]
            for j in range(12):
                At[j, r] += m * L[c, j]
            for i in range(B.shape[0]):
                for a in range(3):
                    W[i, a, r] += m * B[i, a, c]
            Fr[r] += m * Ar[c]
            Fi[r] += m * Ai[c]
    Bt, Wt, P, Br, Wr, kindr, paramsr, dampr = kernels.polynomial_block(B, W, kind, params,
                                                                          damp)
    fb = np.empty(Bt.shape[1])
    return At, Bt, Wt, P, fb, Br, Wr, kindr, paramsr, dampr, Fr, Fi


@numba.njit(cache=True, inline="always", error_model="numpy")
def _cos_sin_small(x):
    """``cos x, sin x`` for ``0 <= x <= pi/2``: Taylor series to x^20 / x^19.

    Truncation error below (pi/2)^21/21! = 3e-16; larger arguments (not produced by the
    step loop) fall back to libm.
    """
    if x > 1.5707963267948966:
        return math.cos(x), math.sin(x)
    z = x * x
    c = 1.0 + z * (-1 / 2 + z * (1 / 24 + z * (-1 / 720 + z * (1 / 40320 + z * (
        -1 / 3628800 + z * (1 / 479001600 + z * (-1 / 87178291200 + z * (
            1 / 20922789888000 + z * (-1 / 6402373705728000 + z * (
                1 / 2432902008176640000))))))))))
    s = x * (1.0 + z * (-1 / 6 + z * (1 / 120 + z * (-1 / 5040 + z * (1 / 362880 + z * (
        -1 / 39916800 + z * (1 / 6227020800 + z * (-1 / 1307674368000 + z * (
            1 / 355687428096000 + z * (-1 / 121645100408832000))))))))))
    return c, s


@numba.njit(cache=True, inline="always", error_model="numpy")
def _dense853(h, q, v, qs, vs, Kq, Kv, Fq, Fv):
    """The 7th-order dense output of a DOP853 step from ``(q, v)`` to ``(qs, vs)``.

    Coefficients ``F`` (7, 6) of position and velocity, as scipy's ``DOP853`` builds
    them: ``F0 = dy``, ``F1 = h f0 - dy``, ``F2 = 2 dy - h (f0 + f1)``, ``F3..6 = h D K``,
    with the stages 13-15 (:func:`_stages` up to ``N_ST_8_DENSE``) in ``K``.
    """
    for r in range(6):
        dq = qs[r] - q[r]
        dv = vs[r] - v[r]
        Fq[0, r] = dq
        Fv[0, r] = dv
        Fq[1, r] = h * Kq[0, r] - dq
        Fv[1, r] = h * Kv[0, r] - dv
        Fq[2, r] = 2.0 * dq - h * (Kq[N_ST_8, r] + Kq[0, r])
        Fv[2, r] = 2.0 * dv - h * (Kv[N_ST_8, r] + Kv[0, r])
        for i in range(4):
            aq = 0.0
            av = 0.0
            for j in range(N_STAGE_ROWS):
                d = _D8_D[i, j]
                aq += d * Kq[j, r]
                av += d * Kv[j, r]
            Fq[3 + i, r] = h * aq
            Fv[3 + i, r] = h * av


@numba.njit(cache=True, inline="always", error_model="numpy")
def _sample(theta, h, method, q, v, Kq, Kv, Fq, Fv, qd, vd):
    """Dense output: state at ``t + theta h`` of the step just taken (DOP853: from the
    coefficients ``Fq, Fv`` of :func:`_dense853`)."""
    if method == METHOD_DOP853:
        x = theta
        y = 1.0 - theta
        for r in range(6):
            aq = ((((((Fq[6, r] * x + Fq[5, r]) * y + Fq[4, r]) * x + Fq[3, r]) * y
                    + Fq[2, r]) * x + Fq[1, r]) * y + Fq[0, r]) * x
            av = ((((((Fv[6, r] * x + Fv[5, r]) * y + Fv[4, r]) * x + Fv[3, r]) * y
                    + Fv[2, r]) * x + Fv[1, r]) * y + Fv[0, r]) * x
            qd[r] = q[r] + aq
            vd[r] = v[r] + av
    elif method != METHOD_RK4:
        k = _tableau(method)
        t1 = theta
        t2 = t1 * theta
        t3 = t2 * theta
        t4 = t3 * theta
        # the stage weights once per sample, not once per component (a third of the
        # cost of a sample)
        w0 = _TAB_P[k, 0, 0] * t1 + _TAB_P[k, 0, 1] * t2 + _TAB_P[k, 0, 2] * t3 + _TAB_P[k, 0, 3] * t4
        w1 = _TAB_P[k, 1, 0] * t1 + _TAB_P[k, 1, 1] * t2 + _TAB_P[k, 1, 2] * t3 + _TAB_P[k, 1, 3] * t4
        w2 = _TAB_P[k, 2, 0] * t1 + _TAB_P[k, 2, 1] * t2 + _TAB_P[k, 2, 2] * t3 + _TAB_P[k, 2, 3] * t4
        w3 = _TAB_P[k, 3, 0] * t1 + _TAB_P[k, 3, 1] * t2 + _TAB_P[k, 3, 2] * t3 + _TAB_P[k, 3, 3] * t4
        w4 = _TAB_P[k, 4, 0] * t1 + _TAB_P[k, 4, 1] * t2 + _TAB_P[k, 4, 2] * t3 + _TAB_P[k, 4, 3] * t4
        w5 = _TAB_P[k, 5, 0] * t1 + _TAB_P[k, 5, 1] * t2 + _TAB_P[k, 5, 2] * t3 + _TAB_P[k, 5, 3] * t4
        w6 = _TAB_P[k, 6, 0] * t1 + _TAB_P[k, 6, 1] * t2 + _TAB_P[k, 6, 2] * t3 + _TAB_P[k, 6, 3] * t4
        for r in range(6):
            aq = (Kq[0, r] * w0 + Kq[1, r] * w1 + Kq[2, r] * w2 + Kq[3, r] * w3
                  + Kq[4, r] * w4 + Kq[5, r] * w5 + Kq[6, r] * w6)
            av = (Kv[0, r] * w0 + Kv[1, r] * w1 + Kv[2, r] * w2 + Kv[3, r] * w3
                  + Kv[4, r] * w4 + Kv[5, r] * w5 + Kv[6, r] * w6)
            qd[r] = q[r] + h * aq
            vd[r] = v[r] + h * av
    else:
        # cubic Hermite between (q, v, f0) and (qn, vn, f1): stored in rows 5, 6 / 0, 4
        th2 = theta * theta
        th3 = th2 * theta
        h00 = 2 * th3 - 3 * th2 + 1
        h10 = th3 - 2 * th2 + theta
        h01 = -2 * th3 + 3 * th2
        h11 = th3 - th2
        for r in range(6):
            qd[r] = h00 * q[r] + h * h10 * Kq[0, r] + h01 * Kq[5, r] + h * h11 * Kq[4, r]
            vd[r] = h00 * v[r] + h * h10 * Kv[0, r] + h01 * Kv[5, r] + h * h11 * Kv[4, r]


@numba.njit(cache=True)
def _detect_period(strobe, m0, m1, kmax, scale, tol):
    """Smallest k <= kmax with ``|y_{j+k} - y_j| / scale <= tol`` for all strobe j in [m0, m1].

    Returns ``(k, d_k)``; ``k = 0`` when no period up to ``kmax`` fits, with the smallest
    distance found.
    """
    best = np.inf
    for k in range(1, kmax + 1):
        if m0 + k > m1:
            break
        d = 0.0
        for j in range(m0, m1 - k + 1):
            for c in range(12):
                e = abs(strobe[j + k, c] - strobe[j, c]) / scale[c]
                if e > d:
                    d = e
        if d < best:
            best = d
        if d <= tol:
            return k, d
    return 0, best


@numba.njit(cache=True, inline="always", error_model="numpy")
def _mean_square_db(a, b):
    """``|10 log10(a / b)|`` of two mean squares [dB] (0 when either is zero)."""
    if a > 0.0 and b > 0.0:
        return abs(10.0 * math.log10(a / b))
    return 0.0


@numba.njit(cache=True, error_model="numpy")
def _isolator_rms(wbuf, n, B, T, kind, params, damp, iso_rms, iso_peak):
    """Per isolator over the states ``wbuf[:n]``: RMS force on the foundation (global
    axes) and the peak ``|local deflection|`` of each local axis.

    Runs once per point, on the states sampled in its final window, so the per-isolator
    forces are not evaluated in windows that turn out not to be the last.
    """
    n_iso = B.shape[0]
    q = np.empty(6)
    v = np.empty(6)
    u_l = np.empty((n_iso, 3))
    f_l = np.empty((n_iso, 3))
    k_l = np.empty((n_iso, 3))
    acc = np.zeros((n_iso, 3))
    peak = np.zeros((n_iso, 3))
    for m in range(n):
        for r in range(6):
            q[r] = wbuf[m, r]
            v[r] = wbuf[m, 6 + r]
        kernels.local_isolator_forces(q, v, B, kind, params, damp, u_l, f_l, k_l)
        for i in range(n_iso):
            for d in range(3):
                g = T[i, 0, d] * f_l[i, 0] + T[i, 1, d] * f_l[i, 1] + T[i, 2, d] * f_l[i, 2]
                acc[i, d] += g * g
                u = abs(u_l[i, d])
                if u > peak[i, d]:
                    peak[i, d] = u
    for i in range(n_iso):
        for d in range(3):
            iso_rms[i, d] = math.sqrt(acc[i, d] / n)
            iso_peak[i, d] = peak[i, d]


# ------------------------------------------------------------------ one step
@numba.njit(cache=True, inline="always", error_model="numpy")
def _add_row6(g, K, j, a):
    """``g + a K[j, :6]`` for a tuple ``g`` of six sums (kept in registers, vectorised)."""
    return (g[0] + a * K[j, 0], g[1] + a * K[j, 1], g[2] + a * K[j, 2], g[3] + a * K[j, 3],
            g[4] + a * K[j, 4], g[5] + a * K[j, 5])


@numba.njit(cache=True, inline="always", error_model="numpy")
def _stages(method, st_first, st_last, t, h, c_t, s_t, omega, q, v, Kq, Kv, qs, vs, At, Bt,
            Wt, P, fb, Br, Wr, kindr, paramsr, dampr, Fr, Fi):
    """Stages ``st_first .. st_last`` of one explicit Runge-Kutta step from ``(t, q, v)``.

    ``At .. Fi``: the design's right-hand side as :func:`_engine_rhs` builds it (passed
    one by one: a tuple unpacked in the step loop costs reference counting of each
    array per stage).
    Dormand-Prince and Tsitouras 5(4): stages 1-6 (stage 6 = 5th-order solution, FSAL
    point; ``qs, vs`` end as that solution). Dormand-Prince 8(5,3): stages 1-12
    (stage 12 on the 8th-order solution, ``qs, vs``), and on a step that is sampled the
    dense output's stages 13-15 (``st_last = N_ST_8_DENSE``); ``qs, vs`` still end as
    the solution (kept in row 16 of ``Kq, Kv`` meanwhile).
    Classical RK4, ``Kq/Kv`` rows: 0 = f(t, y), 1-3 stages, 4 = f(t+h, y_new), 5 = y_new.
    One stage loop and one (inlined) right-hand-side call site for all methods: each
    inlined copy of the model kernel costs seconds of compilation. The excitation's
    cos/sin are evaluated once per distinct stage time (DP5 stages 5 and 6, RK4 stages 2,
    3 and 3, 4 share theirs): at t + h with libm, at the inner stage times by rotating
    ``(c_t, s_t) = (cos, sin)(Omega t)`` through the angle ``Omega c h``, with a short
    series up to pi/2 (steps of at most a quarter period; DOP853's longer transient steps
    fall back to libm there). Returns ``(cos, sin)(Omega (t + h))``.
    """
    embedded = method != METHOD_RK4
    k = _tableau(method)
    tc_prev = -1.0
    cs = 1.0
    sn = 0.0
    cs_end = 1.0
    sn_end = 0.0
    for st in range(st_first, st_last + 1):
        if st == 0:
            tc = 0.0
            for r in range(6):
                qs[r] = q[r]
                vs[r] = v[r]
        elif embedded:
            if st == N_ST_8 + 1:
                for r in range(6):  # the solution, while the dense stages use qs, vs
                    Kq[N_STAGE_ROWS, r] = qs[r]
                    Kv[N_STAGE_ROWS, r] = vs[r]
            tc = _TAB_C[k, st]
            # the stages outermost and the twelve sums in locals: they vectorise (with
            # the components outermost the sums ran 14 % slower per evaluation)
            aq = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
            av = aq
            for m in range(_TAB_NZ_N[k, st]):
                j = _TAB_NZ_J[k, st, m]
                a = _TAB_NZ_A[k, st, m]
                aq = _add_row6(aq, Kq, j, a)
                av = _add_row6(av, Kv, j, a)
            for r in range(6):
                qs[r] = q[r] + h * aq[r]
                vs[r] = v[r] + h * av[r]
        elif st < 4:
            tc = 0.5 if st < 3 else 1.0
            for r in range(6):
                qs[r] = q[r] + tc * h * Kq[st - 1, r]
                vs[r] = v[r] + tc * h * Kv[st - 1, r]
        else:
            tc = 1.0
            for r in range(6):
                qs[r] = q[r] + h / 6.0 * (Kq[0, r] + 2 * Kq[1, r] + 2 * Kq[2, r] + Kq[3, r])
                vs[r] = v[r] + h / 6.0 * (Kv[0, r] + 2 * Kv[1, r] + 2 * Kv[2, r] + Kv[3, r])
            for r in range(6):
                Kq[5, r] = qs[r]
                Kv[5, r] = vs[r]
        for r in range(6):
            Kq[st, r] = vs[r]
        if tc != tc_prev:
            if tc == 1.0:
                cs = math.cos(omega * (t + h))
                sn = math.sin(omega * (t + h))
                cs_end = cs
                sn_end = sn
            elif tc == 0.0:
                cs = c_t
                sn = s_t
            else:
                cx, sx = _cos_sin_small(omega * tc * h)
                cs = c_t * cx - s_t * sx
                sn = s_t * cx + c_t * sx
            tc_prev = tc
        _accel(cs, sn, qs, vs, At, Bt, Wt, P, fb, Br, Wr, kindr, paramsr, dampr, Fr, Fi,
               Kv, st)
    if st_last > N_ST_8:
        for r in range(6):
            qs[r] = Kq[N_STAGE_ROWS, r]
            vs[r] = Kv[N_STAGE_ROWS, r]
    return cs_end, sn_end


@numba.njit(cache=True, inline="always", error_model="numpy")
def _error_scales(r, fac, rtol, atol, q, v, qs, vs, peak):
    """Error scales of position and velocity component ``r``, ``fac (atol + rtol
    amplitude)``, the amplitude the largest of the state before and after the step and
    the running amplitude ``peak``; and how many of the two move (``rtol`` amplitude >=
    ``atol``), for the RMS over the moving components."""
    aq = rtol * max(abs(q[r]), abs(qs[r]), peak[r])
    av = rtol * max(abs(v[r]), abs(vs[r]), peak[6 + r])
    moving = (1 if aq >= atol[r] else 0) + (1 if av >= atol[6 + r] else 0)
    return fac * (atol[r] + aq), fac * (atol[6 + r] + av), moving


@numba.njit(cache=True, inline="always", error_model="numpy")
def _embedded_error(method, h, fac, rtol, atol, q, v, qs, vs, peak, Kq, Kv):
    """Error norm of a 5(4) step: RMS over the state components that move.

    Mixed norm ``atol + rtol * amplitude`` per component (Hairer et al.), the amplitude
    being the larger of the state before and after the step and the running amplitude
    ``peak``. A component counts as moving when ``rtol * amplitude >= atol``: components
    at rest would otherwise dilute the RMS (a vertical force moves only z and z').
    ``fac`` loosens the tolerance (transient relaxation, 1 when off).
    """
    if method == METHOD_DOP853:
        return _error853(h, fac, rtol, atol, q, v, qs, vs, peak, Kq, Kv)
    k = _tableau(method)
    acc = 0.0
    n_act = 0
    for r in range(6):
        eq = 0.0
        ev = 0.0
        for j in range(7):
            eq += _TAB_E[k, j] * Kq[j, r]
            ev += _TAB_E[k, j] * Kv[j, r]
        sq, sv, moving = _error_scales(r, fac, rtol, atol, q, v, qs, vs, peak)
        n_act += moving
        acc += (h * eq / sq) ** 2 + (h * ev / sv) ** 2
    return math.sqrt(acc / max(n_act, 1))


@numba.njit(cache=True, inline="always", error_model="numpy")
def _error853(h, fac, rtol, atol, q, v, qs, vs, peak, Kq, Kv):
    """Error norm of a DOP853 step: the 5th-order estimate corrected by the 3rd-order one,
    ``h |e5|^2 / sqrt((|e5|^2 + 0.01 |e3|^2) n)`` (Hairer et al., Sec. II.10; scipy's
    ``DOP853``), on the scaled components that move (the norm of :func:`_embedded_error`).
    """
    acc5 = 0.0
    acc3 = 0.0
    n_act = 0
    for r in range(6):
        e5q = 0.0
        e5v = 0.0
        e3q = 0.0
        e3v = 0.0
        for j in range(N_ST_8 + 1):
            e5q += _D8_E5[j] * Kq[j, r]
            e5v += _D8_E5[j] * Kv[j, r]
            e3q += _D8_E3[j] * Kq[j, r]
            e3v += _D8_E3[j] * Kv[j, r]
        sq, sv, moving = _error_scales(r, fac, rtol, atol, q, v, qs, vs, peak)
        n_act += moving
        acc5 += (e5q / sq) ** 2 + (e5v / sv) ** 2
        acc3 += (e3q / sq) ** 2 + (e3v / sv) ** 2
    if acc5 == 0.0 and acc3 == 0.0:
        return 0.0
    return h * acc5 / math.sqrt((acc5 + 0.01 * acc3) * max(n_act, 1))


@numba.njit(cache=True, inline="always", error_model="numpy")
def _shrink(method, h, err):
    """The step after a rejected one: ``h max(0.2, 0.9 err^(-1/(p+1)))``, p the order of
    the error estimate (4; DOP853: 7), a fifth of it for a NaN error."""
    if err != err:
        return 0.2 * h
    return h * max(0.2, 0.9 * err ** (-0.125 if method == METHOD_DOP853 else -0.2))


@numba.njit(cache=True, inline="always", error_model="numpy")
def _next_step(method, h, err, log_err_old, prev_rejected):
    """Step-size control: PI control, ``0.9 err^-alpha err_old^beta``. 5(4) pairs:
    Hairer's DOPRI5 constants (beta = 0.04), fewer rejections where the step is limited by
    stability rather than accuracy. DOP853: alpha = 1/8 - 0.75 beta with beta =
    :data:`PI_BETA_8` (scipy's ``DOP853`` and Hairer's default use beta = 0, which
    rejected 10 % of the steps here). Returns ``(h_new, log_err_old_new)``."""
    log_e = math.log(max(err, 1e-10))
    if method == METHOD_DOP853:
        grow = 0.9 * math.exp(-PI_ALPHA_8 * log_e + PI_BETA_8 * log_err_old)
        if prev_rejected:
            grow = min(grow, 1.0)
        return h * min(10.0, max(0.2, grow)), max(log_e, LOG_1E_4)
    grow = 0.9 * math.exp(-0.17 * log_e + 0.04 * log_err_old)  # 0.9 e^-.17 e_old^.04
    if prev_rejected:
        grow = min(grow, 1.0)
    return h * min(10.0, max(0.2, grow)), max(log_e, LOG_1E_4)


# ------------------------------------------------------------------ bundles
# The compiled entry points take their inputs as a few tuples (numba passes tuples of
# arrays and scalars by value, at no cost per call):
#
# designs (stacked on a leading design axis d; systems of equal array shapes):
#   (Minv (D,6,6), L (D,6,12), Bn (D,S,3,6), kindn (D,S,3), paramsn (D,S,3,P), dampn (D,S,3),
#    B (D,N,3,6), T (D,N,3,3), kind (D,N,3), params (D,N,3,P), damp (D,N,3))
#   the first six: the lowered right-hand side (lowering.py); the last five: the full
#   arrays (System.arrays), for the per-isolator forces of the final window
# points (leading axis = point i):
#   (design (n,), Ar (n,6), Ai (n,6), omega (n,), n_transient (n,), P (n,), n_samp (n,),
#    atol (n,12), h_init (n,), h_max (n,), bound_q (n,), bound_v (n,), ref (n,3),
#    conv_rate (n,), relax_rate (n,))
# settings (scalars): (method, n_win_min, n_win_max, rtol, relax_max, max_steps, tol_db,
#    periodic_tol, gated: relaxation only after the contraction gate opens)
# outputs (leading axis = point): (counts, win_rms, samples, iso_rms, iso_peak, strobe,
#    state_rms, y_end, info)
# sequences: the points run in the order ``order``; sequence j is
#   ``order[seq_ptr[j]:seq_ptr[j+1]]``, started from ``y_start[j]``, each later point
#   from the previous point's final state (a sweep); a point alone in its sequence is
#   an independent point. The lanes (one per thread) take the sequences in the order of
#   ``queue``, each the next one left when it has finished its last.


@numba.njit(cache=True, inline="always")
def _design(designs, d):
    Minv, L, Bn, kindn, paramsn, dampn, B, T, kind, params, damp = designs
    return ((Minv[d], L[d], Bn[d], kindn[d], paramsn[d], dampn[d]),
            (B[d], T[d], kind[d], params[d], damp[d]))


@numba.njit(cache=True, inline="always")
def _point(points, i):
    (design, Ar, Ai, omega, n_tr, P, n_samp, atol, h_init, h_max, bound_q, bound_v, ref,
     conv_rate, relax_rate) = points
    return (Ar[i], Ai[i], omega[i], n_tr[i], P[i], n_samp[i], atol[i], h_init[i], h_max[i],
            bound_q[i], bound_v[i], ref[i], conv_rate[i], relax_rate[i])


@numba.njit(cache=True, inline="always")
def _outputs(outputs, i):
    counts, win_rms, samples, iso_rms, iso_peak, strobe, state_rms, y_end, info = outputs
    return (counts[i], win_rms[i], samples[i], iso_rms[i], iso_peak[i], strobe[i],
            state_rms[i], y_end[i], info[i])


# fastmath "contract" only: fused multiply-adds (~10 % faster, each rounded once); no
# reassociation and no assumptions about NaN or inf, which the divergence test relies on
@numba.njit(cache=True, error_model="numpy", fastmath={"contract"})
def integrate_point(rhs, full, point, settings, out, y0):
    """Integrate one frequency point from ``y0`` at t = 0 to a converged steady state.

    ``rhs``, ``full``: the design's lowered and full arrays; ``point``, ``settings``,
    ``out``: this point's entries of the bundles (see above). Time runs from 0 over
    ``n_transient`` whole periods of transient, then windows of ``P`` whole periods each
    (at least ``n_win_min``, at most ``n_win_max``), sampled at ``n_samp`` (even) uniform
    phases per period with the dense output. The loop stops at the end of the first
    window that (i) agrees with the previous one within ``tol_db`` after extrapolating
    the residual transient with ``conv_rate`` and (ii) closes a periodic stroboscopic map
    (period k <= P). The transmitted force at a sample is the translational part of the
    restoring force (Eq. 13); the per-isolator forces are evaluated once, on the sampled
    states of the final window.
    """
    Minv, L, Bn, kindn, paramsn, dampn = rhs
    B, T, kind, params, damp = full
    (Ar, Ai, omega, n_transient, P, n_samp, atol, h_init, h_max, bound_q, bound_v, ref,
     conv_rate, relax_rate) = point
    (method, n_win_min, n_win_max, rtol, relax_max, max_steps, tol_db, periodic_tol,
     gate) = settings
    gate_open, gate_rate, gate_budget, gate_growth, gate_block_min, gate_confirm = gate
    counts, win_rms, samples, iso_rms, iso_peak, strobe, state_rms, y_end, info = out

    At, Bt, Wt, Pb, fb, Br, Wr, kindr, paramsr, dampr, Fr, Fi = _engine_rhs(
        Minv, L, Bn, kindn, paramsn, dampn, Ar, Ai)
    period = 2.0 * math.pi / omega
    dt_s = period / n_samp
    t_w0 = n_transient * period
    # steps that are sampled (the windows) at most H_MAX_SAMPLED periods: the dense
    # output's error inside a step grows faster with h than the step's own
    h_sampled = H_MAX_SAMPLED * period
    win_len = P * period
    conv_factor = 1.0 - math.exp(-conv_rate * win_len) if conv_rate > 0 else 1.0
    nsw = P * n_samp  # samples per window

    q = np.empty(6)
    v = np.empty(6)
    for r in range(6):
        q[r] = y0[r]
        v[r] = y0[6 + r]
    Kq = np.zeros((N_STAGE_ROWS + 1, 6))
    Kv = np.zeros((N_STAGE_ROWS + 1, 6))
    Fq = np.zeros((7, 6))  # DOP853 dense output of the step just taken
    Fv = np.zeros((7, 6))
    qs = np.empty(6)
    vs = np.empty(6)
    qd = np.empty(6)
    vd = np.empty(6)
    wbuf = np.empty((nsw, 12))  # sampled states of the window being accumulated
    win_sum = np.zeros(3)
    win_even = np.zeros(3)      # mean squares over the even / odd samples: the
    win_odd = np.zeros(3)       # aliasing check of the final window
    st_sum = np.zeros(12)
    scale = np.ones(12)
    peak = np.zeros(12)
    any_ref = ref[0] + ref[1] + ref[2] > 0.0

    t = 0.0
    c_t = 1.0  # cos(Omega t), sin(Omega t)
    s_t = 0.0
    nfev = 0
    st_first = 0   # the first step also evaluates stage 0, f(t = 0, y0) (then FSAL)
    sample_fev = 0
    h = h_init
    h_fixed = h_init
    w = 0          # index of the window being accumulated
    s = 0          # global sample index from the start of window 0
    s_per = 0      # = s // n_samp, period of the next sample
    s_ph = 0       # = s % n_samp, its phase index
    t_stop = t_w0 + P * period
    status = -1
    steps = 0
    rejected = 0
    prev_rejected = False
    period_k = 0
    dist = np.inf
    resid = np.inf
    alias = np.nan
    err = 0.0
    log_err_old = LOG_1E_4
    h_min = 1e-12 * period
    # before t_relax the transient's tolerance relaxation sits at its cap relax_max
    t_relax = t_w0 - math.log(relax_max) / relax_rate if relax_rate > 0.0 else t_w0
    # contraction gate (gated relaxation): the transient runs at the uniform tolerance
    # until the strobed state (phase 0 of every period) is seen contracting; see
    # docs/dynamics.md. gate: 0 watching, 1 open (relaxed), 2 not watching, 3 rolled back
    use_gate = gate_open > 0.0 and relax_rate > 0.0 and method != METHOD_RK4
    gate = 0 if use_gate else 2
    t_gate = np.nan
    gate_blk = np.nan
    nb = max((P + 1) // 2, int(gate_block_min))  # periods per block of strobes
    fac_cap = 1.0                        # relaxation allowed by the contraction
    contr = math.exp(-gate_rate * relax_rate * nb * period) if relax_rate > 0.0 else 0.0
    k_str = 1                            # next strobe at k_str periods
    n_blk = 0
    n_blocks = 0
    blk = 0.0
    blk_prev = np.inf
    n_shrink = 0                         # blocks in a row that shrank by contr
    blk_min = np.inf
    z_prev = np.empty(12)
    for c in range(12):
        z_prev[c] = y0[c]
    ck = np.empty(36)                    # checkpoint: q, v, their derivatives, peak
    ck_t = ck_c = ck_s = ck_h = ck_le = 0.0
    save = False
    roll = False

    while True:
        if roll:
            # back to the gate's state, then on at the uniform tolerance: from here the
            # point runs exactly as if the gate had never opened
            roll = False
            gate = 3
            t = ck_t
            c_t = ck_c
            s_t = ck_s
            h = ck_h
            log_err_old = ck_le
            prev_rejected = False
            for r in range(6):
                q[r] = ck[r]
                v[r] = ck[6 + r]
                Kq[0, r] = ck[12 + r]
                Kv[0, r] = ck[18 + r]
            for c in range(12):
                peak[c] = ck[24 + c]
                st_sum[c] = 0.0
            for d in range(3):
                win_even[d] = 0.0
                win_odd[d] = 0.0
            # outputs of the relaxed run's windows, if any: unset, as in a run without it
            for m in range(w):
                for d in range(3):
                    win_rms[m, d] = np.nan
            for m in range(min((w + 1) * P + 1, strobe.shape[0])):
                for c in range(12):
                    strobe[m, c] = np.nan
            w = 0
            s = 0
            s_per = 0
            s_ph = 0
            t_stop = t_w0 + P * period
            period_k = 0
            dist = np.inf
            resid = np.inf
            alias = np.nan
        if steps + rejected >= max_steps:
            status = STEP_LIMIT
            break
        if method != METHOD_RK4:
            if h > h_max:
                h = h_max
            if h > h_sampled and t + h > t_w0:
                h = h_sampled
        else:
            h = h_fixed
        h_try = h
        last = False
        if t + h * (1.0 + 1e-9) >= t_stop:
            h = t_stop - t
            last = True
        # --------------------------------------------------------------- one step
        st_last = _last_stage(method)
        if method == METHOD_DOP853:
            # a step with a sample or a strobe in it also evaluates the dense output's
            # stages (a margin of 1e-6 h: the step may end at t_stop, a rounding off t + h)
            t_reach = t + h * (1.0 + 1e-6)
            if ((s < (w + 1) * nsw and t_w0 + s_per * period + s_ph * dt_s < t_reach)
                    or (gate < 2 and k_str * period <= t_reach)):
                st_last = N_ST_8_DENSE
        cs, sn = _stages(method, st_first, st_last, t, h, c_t, s_t, omega, q, v, Kq, Kv, qs,
                         vs, At, Bt, Wt, Pb, fb, Br, Wr, kindr, paramsr, dampr, Fr, Fi)
        nfev += st_last + 1 - st_first
        st_first = 1
        if method != METHOD_RK4:
            fac = 1.0
            if relax_rate > 0.0 and t + h < t_w0 and (gate == 1 or not use_gate):
                if t + h < t_relax:
                    fac = relax_max
                else:
                    fac = math.exp(relax_rate * (t_w0 - t - h))
                if use_gate and fac > fac_cap:
                    fac = fac_cap
            err = _embedded_error(method, h, fac, rtol, atol, q, v, qs, vs, peak, Kq, Kv)
            if not (err <= 1.0):
                rejected += 1
                prev_rejected = True
                h = _shrink(method, h, err)
                if h < h_min:
                    if gate == 1:
                        roll = True
                        continue
                    status = STEP_TOO_SMALL
                    break
                continue
        steps += 1
        t_new = t_stop if last else t + h
        if st_last == N_ST_8_DENSE:
            _dense853(h, q, v, qs, vs, Kq, Kv, Fq, Fv)
        # -------------------------------------------------- uniform-phase samples
        s_end = (w + 1) * nsw  # samples of window w: s in [w nsw, (w + 1) nsw)
        while s < s_end:
            ts = t_w0 + s_per * period + s_ph * dt_s
            if ts >= t_new:
                break
            theta = (ts - t) / h
            if theta < 0.0:
                theta = 0.0
            _sample(theta, h, method, q, v, Kq, Kv, Fq, Fv, qd, vd)
            f0, f1, f2, _, _, _ = _restoring(qd, vd, L, Bn, Bn, kindn, paramsn, dampn)
            sample_fev += 1
            sw = s - w * nsw
            samples[sw, 0] = f0
            samples[sw, 1] = f1
            samples[sw, 2] = f2
            if sw % 2 == 0:
                win_even[0] += f0 * f0
                win_even[1] += f1 * f1
                win_even[2] += f2 * f2
            else:
                win_odd[0] += f0 * f0
                win_odd[1] += f1 * f1
                win_odd[2] += f2 * f2
            for r in range(6):
                wbuf[sw, r] = qd[r]
                wbuf[sw, 6 + r] = vd[r]
                st_sum[r] += qd[r] * qd[r]
                st_sum[6 + r] += vd[r] * vd[r]
            if s_ph == 0:
                for r in range(6):
                    strobe[s_per, r] = qd[r]
                    strobe[s_per, 6 + r] = vd[r]
            s += 1
            s_ph += 1
            if s_ph == n_samp:
                s_ph = 0
                s_per += 1
        # ------------------------------------------------------- contraction gate
        while gate < 2 and k_str * period <= t_new:
            theta = min(max((k_str * period - t) / h, 0.0), 1.0)
            _sample(theta, h, method, q, v, Kq, Kv, Fq, Fv, qd, vd)
            k_str += 1
            mq = 0.0
            mv = 0.0
            for r in range(6):
                mq = max(mq, peak[r])
                mv = max(mv, peak[6 + r])
            dz = 0.0
            for r in range(6):
                e = abs(qd[r] - z_prev[r]) / max(peak[r], 1e-2 * mq, 1e-300)
                ev = abs(vd[r] - z_prev[6 + r]) / max(peak[6 + r], 1e-2 * mv, 1e-300)
                dz = max(dz, e, ev)
                z_prev[r] = qd[r]
                z_prev[6 + r] = vd[r]
            blk = max(blk, dz)
            n_blk += 1
            if n_blk == nb:
                if blk_prev < np.inf and blk <= contr * blk_prev:
                    n_shrink += 1
                else:
                    n_shrink = 0
                if gate == 0:
                    if t_new + 2.0 * nb * period > t_w0:
                        # too late: the relaxation would not be checked over two blocks
                        # before the windows (and would save little)
                        gate = 2
                    elif n_shrink >= gate_confirm and blk <= gate_open and not last:
                        if gate_budget * blk < 2.0 * rtol:
                            # contracted too far already for a relaxation to pay
                            gate = 2
                        else:
                            gate = 1
                            save = True
                            t_gate = t_new
                            gate_blk = blk
                            blk_min = blk
                            fac_cap = gate_budget * blk / rtol
                elif not (blk <= max(gate_growth * blk_min, GATE_NOISE * rtol)):
                    roll = True
                else:
                    blk_min = min(blk_min, blk)
                    fac_cap = max(gate_budget * blk_min / rtol, 1.0)
                blk_prev = blk
                blk = 0.0
                n_blk = 0
                n_blocks += 1
        if roll:
            continue
        # ---------------------------------------------------------- accept state
        # running amplitude of each component (memory of about two periods): the
        # relative error is measured against the oscillation amplitude, not against the
        # instantaneous value, which passes through zero twice per cycle
        forget = math.exp(-h / (2.0 * period))
        for r in range(6):
            q[r] = qs[r]
            v[r] = vs[r]
            peak[r] = max(abs(q[r]), peak[r] * forget)
            peak[6 + r] = max(abs(v[r]), peak[6 + r] * forget)
        n_fsal = _last_stage(method)
        for r in range(6):
            Kq[0, r] = Kq[n_fsal, r]
            Kv[0, r] = Kv[n_fsal, r]
        t = t_new
        c_t = cs  # the last stage is at t + h: (cos, sin)(Omega t) of the next step
        s_t = sn
        bad = False
        for r in range(6):
            if not (abs(q[r]) <= bound_q and abs(v[r]) <= bound_v):
                bad = True
        if bad:
            if gate == 1 and not save:
                roll = True
                continue
            if save:  # opened at this very step: never relaxed
                gate = 2
                t_gate = np.nan
                gate_blk = np.nan
            status = DIVERGED
            break
        # ------------------------------------------------------- window complete
        if last:
            m = (w + 1) * P
            for r in range(6):
                strobe[m, r] = q[r]
                strobe[m, 6 + r] = v[r]
            big = 0.0
            for d in range(3):
                win_sum[d] = win_even[d] + win_odd[d]
                win_rms[w, d] = math.sqrt(win_sum[d] / nsw)
                big = max(big, win_rms[w, d])
            # aliasing check: RMS from the even against the odd samples (each a uniform
            # grid of n_samp / 2 per period) of the directions that are measured
            alias = 0.0
            for d in range(3):
                use = ref[d] > 0.0 if any_ref else True
                if use and win_rms[w, d] > 1e-12 * big:
                    alias = max(alias, _mean_square_db(win_even[d], win_odd[d]))
                win_even[d] = 0.0
                win_odd[d] = 0.0
            for c in range(12):
                state_rms[c] = math.sqrt(st_sum[c] / nsw)
                st_sum[c] = 0.0
            w += 1
            if w >= 2:
                # residual transient in dB, extrapolated from the change between windows
                resid = 0.0
                for d in range(3):
                    use = ref[d] > 0.0 if any_ref else True
                    a1 = win_rms[w - 1, d]
                    a0 = win_rms[w - 2, d]
                    if use and a1 > 1e-12 * big and a0 > 1e-12 * big:
                        dd = abs(20.0 * math.log10(a1 / a0)) / conv_factor
                        if dd > resid:
                            resid = dd
                # stroboscopic map over the last two windows, state scaled per component
                mq = 0.0
                mv = 0.0
                for r in range(6):
                    mq = max(mq, state_rms[r])
                    mv = max(mv, state_rms[6 + r])
                for r in range(6):
                    scale[r] = max(math.sqrt(2.0) * state_rms[r], 1e-2 * mq, 1e-300)
                    scale[6 + r] = max(math.sqrt(2.0) * state_rms[6 + r], 1e-2 * mv, 1e-300)
                period_k, dist = _detect_period(strobe, (w - 2) * P, w * P, P, scale,
                                                periodic_tol)
                if w >= n_win_min and resid <= tol_db and period_k > 0:
                    status = CONVERGED
                    break
            if w >= n_win_max:
                if gate == 1:
                    roll = True
                    continue
                status = NOT_CONVERGED if period_k > 0 else NOT_PERIODIC
                break
            t_stop = t_w0 + (w + 1) * P * period
        # ------------------------------------------------------- next step size
        if method != METHOD_RK4:
            h, log_err_old = _next_step(method, h_try if last else h, err, log_err_old,
                                        prev_rejected)
            prev_rejected = False
        if save:
            # the gate opened at the end of this step: the state to come back to
            save = False
            ck_t = t
            ck_c = c_t
            ck_s = s_t
            ck_h = h
            ck_le = log_err_old
            for r in range(6):
                ck[r] = q[r]
                ck[6 + r] = v[r]
                ck[12 + r] = Kq[0, r]
                ck[18 + r] = Kv[0, r]
            for c in range(12):
                ck[24 + c] = peak[c]

    if status <= NOT_CONVERGED and w > 0:
        # the window just completed is the final one: per-isolator RMS forces and peak
        # deflections
        _isolator_rms(wbuf, nsw, B, T, kind, params, damp, iso_rms, iso_peak)
    counts[C_STATUS] = status
    counts[C_STEPS] = steps
    counts[C_REJECTED] = rejected
    counts[C_NFEV] = nfev
    counts[C_WINDOWS] = w
    counts[C_PERIOD] = period_k
    counts[C_NSAMP] = nsw
    counts[C_NSTROBE] = w * P + 1 if w > 0 else 0
    counts[C_GATE] = GATE_KEPT if gate == 1 else (GATE_ROLLED_BACK if gate == 3 else GATE_NEVER)
    for r in range(6):
        y_end[r] = q[r]
        y_end[6 + r] = v[r]
    info[I_TEND] = t
    info[I_HLAST] = h
    info[I_STROBE_DIST] = dist
    info[I_RESIDUAL_DB] = resid
    info[I_TWIN0] = t_w0
    info[I_SAMPLE_FEV] = sample_fev + (nsw if status <= NOT_CONVERGED and w > 0 else 0)
    info[I_ALIAS_DB] = alias
    info[I_TGATE] = t_gate
    info[I_GATE_BLOCK] = gate_blk


@intrinsic
def _fetch_add(typingctx, counter, value):
    """``counter[0] += value`` atomically; returns the value before (an LLVM atomicrmw).

    numba has no atomic operations on the CPU: the lanes of :func:`run_sequences` take
    their next sequence from one shared counter with this.
    """
    if not (isinstance(counter, types.Array) and counter.dtype == types.int64
            and counter.ndim == 1 and value == types.int64):
        return None
    sig = types.int64(counter, value)

    def codegen(context, builder, signature, args):
        ary = context.make_array(signature.args[0])(context, builder, args[0])
        return builder.atomic_rmw("add", ary.data, args[1], "seq_cst")

    return sig, codegen


@numba.njit(cache=True)
def _run_lane(designs, points, settings, outputs, order, seq_ptr, y_start, queue, counter):
    """Sequences of ``queue`` until none is left, each taken from the shared ``counter``.

    A function of its own, so that the parallel loop's body is one call: the parfor
    lowering of the tuples' unpacking and the sequence loop cost seconds of compilation.
    """
    design = points[0]
    counts = outputs[0]
    y_end = outputs[7]
    n = queue.shape[0]
    while True:
        k = _fetch_add(counter, np.int64(1))
        if k >= n:
            break
        j = queue[k]
        y = y_start[j].copy()
        for m in range(seq_ptr[j], seq_ptr[j + 1]):
            i = order[m]  # point i, output row m
            rhs, full = _design(designs, design[i])
            integrate_point(rhs, full, _point(points, i), settings, _outputs(outputs, m), y)
            if counts[m, C_STATUS] >= DIVERGED:
                for c in range(12):
                    y[c] = 0.0
            else:
                for c in range(12):
                    y[c] = y_end[m, c]


@numba.njit(cache=True, parallel=True)
def run_sequences(designs, points, settings, outputs, order, seq_ptr, y_start, queue,
                  n_lanes):
    """Run sequences of points (independent points, sweeps) in parallel on ``n_lanes``
    lanes (one per thread).

    See the bundles above: inputs of point ``i = order[m]`` go to output row ``m``.
    Along a sequence every point starts from the previous point's final state (every
    point ends at a whole number of periods, phase 0 of the excitation, so the carried
    state and the excitation phase are continuous); after a failed point (diverged, step
    limit) the next one restarts from rest.

    One ``prange`` iteration per lane (numba's prange splits its range statically into
    contiguous blocks; the chunk-size setting has no effect with the OpenMP layer), and
    each lane takes the next sequence of ``queue`` (sequence numbers, the costliest
    first) when it has finished one: a lane whose thread is slowed (another process on
    its core) takes fewer, and no lane waits for a share fixed in advance.
    """
    counter = np.zeros(1, dtype=np.int64)
    for _lane in numba.prange(n_lanes):
        _run_lane(designs, points, settings, outputs, order, seq_ptr, y_start, queue,
                  counter)


# ------------------------------------------------------------------ flow map
@numba.njit(cache=True, error_model="numpy", fastmath={"contract"})
def flow_point(method, rhs, Ar, Ai, omega, y0, t0, t1, rtol, atol, h_init, h_max, max_steps,
               fixed, t_out, y_out, y_end, counts, steps_out):
    """The flow map of ``M q'' + R(q, q') = F(t)``: the state at ``t1`` from ``(t0, y0)``.

    Adaptive ``method`` (Dormand-Prince or Tsitouras 5(4)) with the steady-state engine's
    step, error norm and step control (:func:`integrate_point`). When ``fixed`` is not
    empty, exactly the steps
    ``fixed`` (no error control: a replay of a recorded step sequence, so that
    trajectories from nearby starts are differentiable in the start). States at the
    times ``t_out`` (increasing, within ``[t0, t1]``) from the dense output into
    ``y_out``; accepted step sizes into ``steps_out`` (as far as it holds them).
    ``counts``: status, accepted steps, rejected steps, right-hand-side evaluations.
    """
    Minv, L, Bn, kindn, paramsn, dampn = rhs
    At, Bt, Wt, Pb, fb, Br, Wr, kindr, paramsr, dampr, Fr, Fi = _engine_rhs(
        Minv, L, Bn, kindn, paramsn, dampn, Ar, Ai)
    q = np.empty(6)
    v = np.empty(6)
    for r in range(6):
        q[r] = y0[r]
        v[r] = y0[6 + r]
    Kq = np.zeros((N_STAGE_ROWS + 1, 6))
    Kv = np.zeros((N_STAGE_ROWS + 1, 6))
    Fq = np.zeros((7, 6))  # DOP853 dense output of the step just taken
    Fv = np.zeros((7, 6))
    qs = np.empty(6)
    vs = np.empty(6)
    qd = np.empty(6)
    vd = np.empty(6)
    peak = np.zeros(12)
    period = 2.0 * math.pi / omega
    h_max = min(h_max, 0.25 * period)  # the stage times' small-angle rotation needs it
    n_fixed = fixed.shape[0]
    n_out = t_out.shape[0]
    n_rec = steps_out.shape[0]
    t = t0
    c_t = math.cos(omega * t0)
    s_t = math.sin(omega * t0)
    h = h_init
    st_first = 0
    steps = 0
    rejected = 0
    nfev = 0
    prev_rejected = False
    log_err_old = LOG_1E_4
    err = 0.0
    h_min = 1e-12 * max(abs(t1 - t0), period)
    n_fsal = _last_stage(method)
    k_out = 0
    status = CONVERGED
    while k_out < n_out and t_out[k_out] <= t0:
        for r in range(12):
            y_out[k_out, r] = y0[r]
        k_out += 1
    while True:
        # a replay takes exactly its steps (their sum is t1 - t0 up to rounding)
        if n_fixed > 0:
            if steps >= n_fixed:
                break
        elif t >= t1:
            break
        if steps + rejected >= max_steps:
            status = STEP_LIMIT
            break
        if n_fixed > 0:
            h = fixed[steps]
        elif h > h_max:
            h = h_max
        last = False
        if n_fixed > 0:
            last = steps == n_fixed - 1
        elif t + h * (1.0 + 1e-9) >= t1:
            h = t1 - t
            last = True
        st_last = _last_stage(method)
        if method == METHOD_DOP853 and k_out < n_out and t_out[k_out] <= t + h * (1.0 + 1e-6):
            st_last = N_ST_8_DENSE
        cs, sn = _stages(method, st_first, st_last, t, h, c_t, s_t, omega, q, v, Kq, Kv, qs,
                         vs, At, Bt, Wt, Pb, fb, Br, Wr, kindr, paramsr, dampr, Fr, Fi)
        nfev += st_last + 1 - st_first
        st_first = 1
        if n_fixed == 0:
            err = _embedded_error(method, h, 1.0, rtol, atol, q, v, qs, vs, peak, Kq, Kv)
            if not (err <= 1.0):
                rejected += 1
                prev_rejected = True
                h = _shrink(method, h, err)
                if h < h_min:
                    status = STEP_TOO_SMALL
                    break
                continue
        if steps < n_rec:
            steps_out[steps] = h
        steps += 1
        t_new = t1 if (last and n_fixed == 0) else t + h
        if st_last == N_ST_8_DENSE:
            _dense853(h, q, v, qs, vs, Kq, Kv, Fq, Fv)
        while k_out < n_out and t_out[k_out] <= t_new:
            theta = (t_out[k_out] - t) / h
            theta = min(max(theta, 0.0), 1.0)
            _sample(theta, h, method, q, v, Kq, Kv, Fq, Fv, qd, vd)
            for r in range(6):
                y_out[k_out, r] = qd[r]
                y_out[k_out, 6 + r] = vd[r]
            k_out += 1
        forget = math.exp(-h / (2.0 * period))
        for r in range(6):
            q[r] = qs[r]
            v[r] = vs[r]
            peak[r] = max(abs(q[r]), peak[r] * forget)
            peak[6 + r] = max(abs(v[r]), peak[6 + r] * forget)
            Kq[0, r] = Kq[n_fsal, r]
            Kv[0, r] = Kv[n_fsal, r]
        t = t_new
        c_t = cs
        s_t = sn
        if last:
            break
        if n_fixed == 0:
            h, log_err_old = _next_step(method, h, err, log_err_old, prev_rejected)
            prev_rejected = False
    finite = True
    for r in range(6):
        if not (abs(q[r]) < np.inf and abs(v[r]) < np.inf):
            finite = False
    if not finite and status == CONVERGED:
        status = DIVERGED
    for r in range(6):
        y_end[r] = q[r]
        y_end[6 + r] = v[r]
    counts[0] = status
    counts[1] = steps
    counts[2] = rejected
    counts[3] = nfev
    return t


@numba.njit(cache=True, parallel=True)
def run_flows(method, designs, design, Ar, Ai, omega, y0, t0, t1, rtol, atol, h_init, h_max,
              max_steps, fixed, n_fixed, t_out, y_out, y_end, counts, steps_out, t_end,
              n_lanes):
    """:func:`flow_point` for every start ``i`` (leading axis), in parallel.

    ``fixed[i, :n_fixed[i]]``: the step sequence of start i to replay (``n_fixed[i] = 0``:
    adaptive). Starts are dealt to the ``n_lanes`` lanes round-robin.
    """
    for lane in numba.prange(n_lanes):
        _flow_lane(lane, n_lanes, method, designs, design, Ar, Ai, omega, y0, t0, t1, rtol,
                   atol, h_init, h_max, max_steps, fixed, n_fixed, t_out, y_out, y_end,
                   counts, steps_out, t_end)


@numba.njit(cache=True)
def _flow_lane(lane, n_lanes, method, designs, design, Ar, Ai, omega, y0, t0, t1, rtol, atol,
               h_init, h_max, max_steps, fixed, n_fixed, t_out, y_out, y_end, counts,
               steps_out, t_end):
    for i in range(lane, y0.shape[0], n_lanes):
        rhs, _ = _design(designs, design[i])
        t_end[i] = flow_point(method, rhs, Ar[i], Ai[i], omega[i], y0[i], t0[i], t1[i], rtol,
                              atol[i], h_init[i], h_max[i], max_steps, fixed[i, :n_fixed[i]],
                              t_out, y_out[i], y_end[i], counts[i], steps_out[i])

"""Regression values: numbers a test pins beside its independent check, with where each came
from.  A test asserts first against its reference (a closed form, mpmath, a refined run, the
other solver); these values only guard against an unnoticed change, and each names the
computation that produced it.  Change one only with the reason in the commit."""

#: in-plane fold of the paper's rod (Table 1, Stokes) at L_ee/L = 0.5, N/m: `critical_load`
#: with its default accuracy control (N = 40/56); the test's reference is the fold system
#: re-solved at N = 80, which it meets to 1e-9
FOLD_AT_HALF = 12.9367052408

#: out-of-plane drift of the same rod at L_ee/L = 0.5, N/m: `critical_load_out_of_plane` at
#: N = 40 / 56 (error estimate 9e-8); the time domain confirms the growth on either side
#: (tests/test_outofplane_sim.py)
DRIFT_AT_HALF = 7.1991355

#: drift of the pinned-free Table 1 rod (Stokes) in beta = F L^3 / EI: `critical_load` (N =
#: 48 / 64); the simulator's Jacobian changes sign between 0.99 and 1.01 of it, and the
#: out-of-plane family meets it to 1.5e-10 (tests/test_accuracy.py)
PINNED_FREE_DRIFT_BETA = 30.5721853

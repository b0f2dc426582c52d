"""Every size at which the toolbox switches between a dense and a sparse (or low-rank) computation, in one place.

A switch changes only how a result is computed, never what it is (the tests compare both sides of each to
1e-13); the sizes are where the two paths' timings cross on a 2-core machine, measured as each comment says.
The public names (``sptoolbox.models.DENSE_LIMIT``, ``sptoolbox.reference.COST_LIMIT``,
``sptoolbox.experiment.SPARSE_SIMULATION_STATES``) are these values, re-exported.
"""

from __future__ import annotations

__all__ = [
    "COST_LIMIT",
    "DECOMPOSE_STATES",
    "DENSE_EIG_AGENTS",
    "DENSE_LIMIT",
    "EIG_GRAMIAN_MIN_STATES",
    "LOWRANK_MIN_STATES",
    "RIGHTMOST_POLES_STATES",
    "SPARSE_SIMULATION_STATES",
    "SYLVESTER_MIN_STATES",
]

#: Largest number of states (n s) for which a network's dense n s x n s matrices are formed (``full()``,
#: ``to_sp()``, the dense closed loop); above, only the sparse forms.
DENSE_LIMIT = 3000

#: Below this many agents, eigenvalue problems on n x n Laplacians are solved densely (LAPACK is faster and more
#: robust than ARPACK there); from it on, sparse shift-invert Lanczos.
DENSE_EIG_AGENTS = 1500

#: Below this many states a network's aggregate model comes from ``decompose()`` (the SP form itself); above, from
#: a sparse saddle-point solve that gives the same (As, Bs) without dense n s x n s matrices.
DECOMPOSE_STATES = 500

#: From this many states on, the reduced designs' experiment is simulated on the sparse network instead of its
#: dense form: measured at 500 agents, 0.35 s vs 0.69 s (central) and 0.16 s vs 0.59 s (decentral); at 250 equal.
SPARSE_SIMULATION_STATES = 256

#: From this many states on, the simulator's forcing block comes from the exosystem's steady-state map (one real
#: Schur form and one Sylvester solve for every step length) instead of exponentials of size n + 2c: at n = 1000
#: with 640 exosystem states, one n x n exponential instead of four of size 1,500.
SYLVESTER_MIN_STATES = 256

#: From this many states on, a network's K0 is checked by its few rightmost closed-loop poles (ARPACK or the
#: certified shift-invert Lanczos on the sparse loop) instead of all of them (dense: 0.6 s at 1,000 states, 3.4 s
#: at 2,000; the sparse path 0.03 s and 0.1 s for a symmetric loop).
RIGHTMOST_POLES_STATES = 1000

#: ``method="auto"`` costs a network gain by low-rank ADI from this many states on (dense Lyapunov below).
LOWRANK_MIN_STATES = 1000

#: Largest network (states) whose cost ``method="dense"`` still computes by a dense Lyapunov solve. Measured on a
#: shared, loaded 2-core machine: 3.7 s at 1,000 states, 13-14 s at 2,000.
COST_LIMIT = 2000

#: From this many states on, the Lyapunov solve of a cost goes through an eigendecomposition when its eigenvectors
#: are well conditioned (network closed loops are nearly normal): about half the CPU of the real Schur form plus
#: LAPACK trsyl, whose n x n solve is unblocked (measured at 1,000 states: 1.3 s vs 2.7 s).
EIG_GRAMIAN_MIN_STATES = 256

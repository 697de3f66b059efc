"""deliversim: predict a human box delivery by inverse-dynamics trajectory optimisation.

The public names are re-exported here; see the README for the command line.
"""

import os

# One thread for the linear algebra under IPOPT (MUMPS/BLAS): on a small machine their
# thread pools spin and steal the CPU from the function evaluations (measured: a carrying
# step 12.9 s -> 10.6 s wall). Set before CasADi loads them; a user's own setting wins.
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

from deliversim.model.skeleton import DOF_NAMES, Skeleton, load_skeleton  # noqa: E402

__all__ = ["DOF_NAMES", "Skeleton", "load_skeleton"]
__version__ = "0.1.0"

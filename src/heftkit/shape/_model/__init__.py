"""The GPIS model in numpy terms: what is computed, not how fast.

* :mod:`.kernel` -- the thin-plate covariance (public as :class:`heftkit.shape.ThinPlateKernel`);
* :mod:`.domain` -- the valid domain ball, the kernel range, point-cloud subsampling;
* :mod:`.prior` -- the prior mean, the boundary points S, the free-space site formula;
* :mod:`.training` -- row kinds, blocks of rows, the growable training set;
* :mod:`.factor` -- the growable Cholesky factor ``K = L Lᵀ`` (and ``L⁻¹``);
* :mod:`.cache` -- ``V = L⁻¹ K(X, Q)`` at a fixed query set, kept current by row appends;
* :mod:`.free_space` -- the generator of free-space EP sites;
* :mod:`.posterior` -- the fitted GP: the pieces above together, appends, queries, rebuilds.

Nothing here imports numba: the hot paths go through :mod:`heftkit.shape._engine`, loaded on
first use.
"""

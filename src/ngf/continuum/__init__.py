"""Continuum layer: the nonlocal granular fluidity (NGF) model, pure numpy/scipy.

Public entry points
-------------------
solve_annular(R, Ro, mu_wall, rheology, A, *, bc, d, P, m, n)
    Axisymmetric NGF in an annulus with mu(r) = mu_wall (R/r)^2.
solve_annular_profile(r, mu, rheology, A, ...)
    Axisymmetric NGF for any (measured) mu(r) profile.
solve_annular_velocity(R, Ro, V, rheology, A, ...)
    The mu_wall for which the inner wall moves at V (root-find), and its solution.
solve_planar(H, mu, rheology, A, ...)
    Planar shear between walls a distance H apart (uniform or any mu(y)).
solve_gravity_shear(H, tau, rheology, A, *, P_top, weight, P, bc, d, m, n)
    Planar shear under gravity: uniform tau, P rising downwards, mu = tau/P(y).
solve_gravity_shear_profile(y, mu, rheology, A, *, P, ...)
    The same for measured mu(y), P(y) profiles.
solve_chute(W, mu_w, rheology, A, *, P, bc, d, m, n, half)
    Vertical chute: mu = mu_w |1 - 2x/W|, velocity along gravity.
solve_chute_profile(x, mu, rheology, A, *, P, ...)
    The same for measured mu(x), P(x) profiles (full width).
stability_eigenvalue(x, mu, mu_s, A, d, bc)
    Largest eigenvalue of the dynamic NGF's linearisation about g = 0.
chute_threshold(W, mu_s, A, d, bc), gravity_shear_threshold(H, mu_s, A, ...)
    The critical wall stress ratio of flow (from the dynamic form).
solve_fluidity(x, k, g_loc, geometry, bc)
    The bare tridiagonal solve on a given grid.

``bc`` is ``"dirichlet"`` or ``"neumann"`` (both walls) or a pair
``(bc_at_x0, bc_at_x_end)``.
NGFSolution
    The result object (arrays r, mu, g, g_loc, I, v, ...; status, message, success).

This package never imports :mod:`ngf.dem`.
"""
from ngf.continuum.fluidity import NGFSolution, local_fluidity, solve_fluidity
from ngf.continuum.annular import (default_points, solve_annular, solve_annular_profile,
                                   solve_annular_velocity)
from ngf.continuum.planar import solve_planar
from ngf.continuum.flows import (solve_chute, solve_chute_profile, solve_gravity_shear,
                                 solve_gravity_shear_profile)
from ngf.continuum.stability import chute_threshold, gravity_shear_threshold, stability_eigenvalue

__all__ = ["NGFSolution", "solve_annular", "solve_annular_profile", "solve_annular_velocity",
           "solve_planar", "solve_fluidity", "local_fluidity", "default_points",
           "solve_gravity_shear", "solve_gravity_shear_profile", "solve_chute", "solve_chute_profile",
           "stability_eigenvalue", "chute_threshold", "gravity_shear_threshold"]

"""Continuum layer: the nonlocal granular fluidity (NGF) model, pure numpy/scipy.

Public entry points
-------------------
solve_annular(R, Ro, mu_wall, rheology, A, bc, d, P, m, n)
    Axisymmetric NGF in an annulus with mu(r) = mu_wall (R/r)^2.
solve_annular_profile(r, mu, rheology, A, ...)
    Axisymmetric NGF for any (measured) mu(r) profile.
solve_annular_velocity(R, Ro, V, rheology, A, ...)
    The mu_wall for which the inner wall moves at V (root-find), and its solution.
solve_planar(H, mu, rheology, A, ...)
    Planar shear between walls a distance H apart (uniform or any mu(y)).
solve_fluidity(x, k, g_loc, geometry, bc)
    The bare tridiagonal solve on a given grid.
NGFSolution
    The result object (arrays r, mu, g, g_loc, I, v, ...; status, message, success).

This package never imports :mod:`ngf.dem`.
"""
from ngf.continuum.fluidity import NGFSolution, local_fluidity, solve_fluidity
from ngf.continuum.annular import (default_points, solve_annular, solve_annular_profile,
                                   solve_annular_velocity)
from ngf.continuum.planar import solve_planar

__all__ = ["NGFSolution", "solve_annular", "solve_annular_profile", "solve_annular_velocity",
           "solve_planar", "solve_fluidity", "local_fluidity", "default_points"]

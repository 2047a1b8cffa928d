"""Periodic images of the two shear cells, shared by the engine and the coarse-graining.

The planar cell is periodic along x with period ``L`` (image ``s`` of a grain is shifted by
``s L``); the annular sector of angle Θ is closed by rotational periodicity (image ``s`` is
rotated by ``s Θ``, positions and vectors alike).  Both the DEM kernels (:mod:`ngf.dem`) and
the coarse-graining kernels (:mod:`ngf.measure`) need these images, and ``measure`` must not
depend on the engine, so they live here.

The geometry is read from four slots of the packed kernel parameter array (the rest of the
array is the contact law's, :mod:`ngf.dem.contact`): ``P_L`` the planar period, ``P_COS`` and
``P_SIN`` the cosine and sine of Θ, ``P_GEOM`` the geometry code.
"""
from __future__ import annotations

import numba as nb

# slots of the kernel parameter array that describe the periodic cell
P_L = 7       # planar: period along x
P_COS = 8     # annular: cos Θ (image rotation)
P_SIN = 9     # annular: sin Θ
P_GEOM = 11   # geometry code (GEOM_*)

GEOM_PLANAR = 0
GEOM_ANNULAR = 1


@nb.njit(cache=True, inline="always")
def image_of(geom, s, xb, yb, vxb, vyb, p):
    """Position and velocity of the periodic image ``s`` of grain b."""
    if s == 0:
        return xb, yb, vxb, vyb
    if geom == GEOM_PLANAR:
        return xb + s * p[P_L], yb, vxb, vyb
    c = p[P_COS]
    sn = p[P_SIN] if s > 0 else -p[P_SIN]
    return (c * xb - sn * yb, sn * xb + c * yb, c * vxb - sn * vyb, sn * vxb + c * vyb)


@nb.njit(cache=True, inline="always")
def force_back(geom, s, fx, fy, p):
    """Rotate a force computed in the image frame of b back to b's frame."""
    if s == 0 or geom == GEOM_PLANAR:
        return fx, fy
    c = p[P_COS]
    sn = -p[P_SIN] if s > 0 else p[P_SIN]
    return c * fx - sn * fy, sn * fx + c * fy

"""Wall kinematics and wall loads, per geometry (numba kernels).

Wall grains are glued into rigid bodies with prescribed motion (infinite
mass).  Grains are stored flowing first, then wall 1, then wall 2:
``ranges = [n_flow, end_of_wall_1, n]``.

Wall state array ``W`` (indices ``W_*``) holds the wall positions, velocities
and the loads (forces, torque) exerted on them by the flowing grains in the last
force evaluation.  Wall parameters ``wp`` (indices ``WP_*``) are constants.

Planar cell: wall 1 = bottom (fixed), wall 2 = top, moving at ``V_w`` along x
and at ``(P_meas − P_w) d / g_p`` along y, ``P_meas = F_y(top) / L``.

Annular cell: wall 1 = inner wall (centres on radius R), turning rigidly at
Ω = V_w / R (its grains carry spin Ω, so every contact point moves with the
body); wall 2 = outer wall (centres on radius R_o), not turning, moving
radially at ``(P(R_o) − P_w) d / g_p`` with ``P(R_o)`` the outward radial load
on its grains divided by the arc ``R_o Θ``; its grains keep their angles.
"""
from __future__ import annotations

import math

import numba as nb

from ngf.dem.contact import GEOM_PLANAR

# wall state: slots 0-3 are the moving walls' state, each name one quantity of one cell kind
# planar cell (top wall)
W_TOP_X = 0    # top-wall travel along x
W_TOP_Y = 1    # top-wall height (centre line)
W_TOP_VX = 2   # top-wall velocity along x
W_TOP_VY = 3   # top-wall velocity along y
# annular cell
W_ANGLE = 0    # inner-wall turn angle
W_RO = 1       # outer-wall radius R_o
W_OMEGA = 2    # inner-wall angular velocity
W_RO_RATE = 3  # dR_o/dt
# both: the loads of the last force evaluation
W_F1X = 4      # load on wall 1 (x)
W_F1Y = 5      # load on wall 1 (y)
W_F2X = 6      # load on wall 2 (x)
W_F2Y = 7      # load on wall 2 (y)
W_T1 = 8       # torque on wall 1 about the origin
W_T2 = 9       # torque on wall 2 about the origin
W_P2 = 10      # annular: radial load on wall 2 (outward positive)
N_W = 11

# wall parameters
WP_VW = 0      # driving speed V_w
WP_GP = 1      # g_p of the pressure control
WP_PW = 2      # target pressure P_w
WP_L = 3       # planar: period; annular: sector angle Θ
WP_D = 4       # length unit d
WP_R = 5       # annular: inner radius R
N_WP = 6


@nb.njit(cache=True)
def move_walls(geom, x, y, vx, vy, w, ranges, W, wp, dt):
    """Advance wall bodies by dt and set their grains' positions and velocities."""
    if geom == GEOM_PLANAR:
        vyw = (W[W_F2Y] / wp[WP_L] - wp[WP_PW]) * wp[WP_D] / wp[WP_GP]
        vxw = wp[WP_VW]
        W[W_TOP_VX] = vxw
        W[W_TOP_VY] = vyw
        W[W_TOP_X] += vxw * dt
        W[W_TOP_Y] += vyw * dt
        for i in range(ranges[1], ranges[2]):
            x[i] += vxw * dt
            y[i] = W[W_TOP_Y]
            vx[i] = vxw
            vy[i] = vyw
            w[i] = 0.0
        for i in range(ranges[0], ranges[1]):
            vx[i] = 0.0
            vy[i] = 0.0
            w[i] = 0.0
    else:
        om = wp[WP_VW] / wp[WP_R]
        W[W_OMEGA] = om
        W[W_ANGLE] += om * dt
        c = math.cos(om * dt)
        sn = math.sin(om * dt)
        for i in range(ranges[0], ranges[1]):
            xi = x[i]
            yi = y[i]
            x[i] = c * xi - sn * yi
            y[i] = sn * xi + c * yi
            vx[i] = -om * y[i]
            vy[i] = om * x[i]
            w[i] = om
        ro = W[W_RO]
        vr = (W[W_P2] / (ro * wp[WP_L]) - wp[WP_PW]) * wp[WP_D] / wp[WP_GP]
        ro_new = ro + vr * dt
        W[W_RO_RATE] = vr
        W[W_RO] = ro_new
        f = ro_new / ro
        for i in range(ranges[1], ranges[2]):
            x[i] *= f
            y[i] *= f
            vx[i] = vr * x[i] / ro_new
            vy[i] = vr * y[i] / ro_new
            w[i] = 0.0


@nb.njit(cache=True)
def wall_loads(geom, x, y, fx, fy, ranges, W):
    """Sum the forces (and torques about the origin) on each wall's grains."""
    f1x = 0.0
    f1y = 0.0
    t1 = 0.0
    for i in range(ranges[0], ranges[1]):
        f1x += fx[i]
        f1y += fy[i]
        t1 += x[i] * fy[i] - y[i] * fx[i]
    f2x = 0.0
    f2y = 0.0
    t2 = 0.0
    p2 = 0.0
    for i in range(ranges[1], ranges[2]):
        f2x += fx[i]
        f2y += fy[i]
        t2 += x[i] * fy[i] - y[i] * fx[i]
        if geom != GEOM_PLANAR:
            p2 += (x[i] * fx[i] + y[i] * fy[i]) / math.sqrt(x[i] * x[i] + y[i] * y[i])
    W[W_F1X] = f1x
    W[W_F1Y] = f1y
    W[W_F2X] = f2x
    W[W_F2Y] = f2y
    W[W_T1] = t1
    W[W_T2] = t2
    W[W_P2] = p2

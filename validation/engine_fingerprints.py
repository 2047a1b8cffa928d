"""Engine fingerprints: does a change of the engine keep every number?

    python validation/engine_fingerprints.py > new.txt && diff validation/engine_fingerprints.txt new.txt

Every cell kind (planar, annular, the free cell with gravity), both integrators, 1 and 2
threads, both force kernels, small blocks (many blocks and crossing pairs), clamp off, μ = 0,
k_t = 0, large cells with the defaults (sorted, compact, blocks of 1,024), whole protocols
(``run()``, data checksums) and the O(N²) oracle.  Prints one line per case: its name and the
first 20 hex digits of a SHA-256 over its state arrays, wall state, accumulators and list.
``engine_fingerprints.txt`` holds the lines of the engine before the refactor of 15 Dec
(3a5cc37), which the refactor reproduces line for line, except the four ``run`` lines: they
hash whole run files, whose profiles the composed coarse-graining (``ngf.measure.cg``)
changed by rounding (at most 6e-15 of a variable's largest value; the trajectories and wall
records identical: ``validation/cg_compare.py --base 6b18a4c``), and hold its lines since.  Seconds with a warm numba cache,
about 2 minutes with a cold one.
"""
import hashlib
import sys
from pathlib import Path

import numpy as np

from ngf.campaign.cache import data_checksum
from ngf.dem import AnnularCell, PlanarCell, run
from ngf.dem.run import Simulation
from ngf.material import Material

STATE = ("x", "y", "vx", "vy", "w", "ax", "ay", "aw", "bx", "by", "bw", "fx", "fy", "tq", "gid")


def sha(sim):
    h = hashlib.sha256()
    for name in STATE:
        h.update(np.ascontiguousarray(getattr(sim.st, name)).tobytes())
    h.update(np.ascontiguousarray(sim.W).tobytes())
    h.update(np.ascontiguousarray(sim.acc).tobytes())
    n = sim.nl.npairs
    for name in ("nbr", "img", "hist", "fn", "ft"):
        h.update(np.ascontiguousarray(getattr(sim.nl, name)[:n]).tobytes())
    return h.hexdigest()[:20]


def stepped(cell, mat, integ, threads, compact, block_grains=64, steps=1500, **kw):
    sim = Simulation(cell, mat, seed=1, integrator=integ, threads=threads, block_grains=block_grains,
                     compact=compact, **kw)
    sim.advance(steps // 3)
    sim.set_contact_radii(0.9)
    sim.advance(steps - steps // 3)
    return sim


out = []
mats = {"mu0.4": Material(mu_surf=0.4), "mu0": Material(mu_surf=0.0),
        "noclamp": Material(mu_surf=0.4, clamp=False)}
small = {"planar": PlanarCell(V=1.0, gap=10, width=12, exclude=2),
         "annular": AnnularCell(R=10.0, sector=0.25, V=1.0)}
for cname, cell in small.items():
    for mname, mat in mats.items():
        for integ in ("verlet", "gear3"):
            for threads in (1, 2):
                for compact in (False, True):
                    if mname != "mu0.4" and (threads == 2 or integ == "gear3"):
                        continue
                    s = stepped(cell, mat, integ, threads, compact, sort=True)
                    out.append((f"{cname} {mname} {integ} t{threads} {'compact' if compact else 'rows'}", sha(s)))
                    print(*out[-1], flush=True)
# a large cell with the defaults (sorted, compact, blocks of 1024)
big = AnnularCell(R=50.0, sector=0.125, V=2.5)
for threads in (1, 2):
    s = Simulation(big, Material(mu_surf=0.4), seed=2, threads=threads)
    s.advance(600)
    out.append((f"annular R50 default t{threads} (n={s.st.n})", sha(s)))
    print(*out[-1], flush=True)
bigp = PlanarCell(V=0.5, gap=50, width=50)
s = Simulation(bigp, Material(mu_surf=0.1), seed=2, threads=2)
s.advance(600)
out.append((f"planar 50x50 default t2 (n={s.st.n})", sha(s)))
print(*out[-1], flush=True)
# the whole protocol
mat = Material(mu_surf=0.4)
cells = [PlanarCell(V=1.0, gap=12, width=10, travel_steady=2.0, travel_average=2.0, n_snapshots=8, n_blocks=2),
         AnnularCell(R=10.0, sector=0.25, V=2.5, travel_steady=2.0, travel_average=2.0, n_snapshots=8, n_blocks=2)]
for c in cells:
    for integ in ("verlet", "gear3"):
        ds = run(c, mat, seed=3, integrator=integ)
        out.append((f"run {c.kind} {integ}", data_checksum(ds)[:20]))
        print(*out[-1], flush=True)
# the oracle on a sheared state
try:
    from ngf.dem import pairs as contact
except ImportError:
    from ngf.dem import contact
s = stepped(small["annular"], mats["mu0.4"], "verlet", 1, False)
st = s.st
h = np.zeros((st.n, st.n, 3))
fx = np.zeros(st.n); fy = np.zeros(st.n); tq = np.zeros(st.n)
for _ in range(3):
    contact.all_pairs_forces(st.x, st.y, st.vx, st.vy, st.w, st.rad, st.inv_m, st.body, h, fx, fy, tq, s.p)
out.append(("oracle annular", hashlib.sha256(fx.tobytes() + fy.tobytes() + tq.tobytes() + h.tobytes()).hexdigest()[:20]))
print(*out[-1], flush=True)
# k_t = 0, and a free cell with gravity (dense random disks falling in a periodic strip)
s = stepped(small["planar"], Material(mu_surf=0.4, kt_kn=0.0), "verlet", 1, False)
out.append(("planar kt0 verlet", sha(s)))
print(*out[-1], flush=True)
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from conftest import make_sim
rng = np.random.default_rng(5)
nx_, ny_ = 8, 8
gx, gy = np.meshgrid(np.arange(nx_) * 1.05 + 0.5, np.arange(ny_) * 1.05 + 0.5)
xx, yy = gx.ravel() + 0.01 * rng.standard_normal(64), gy.ravel()
v = 0.3 * rng.standard_normal((3, 64))
for integ in ("verlet", "gear3"):
    s = make_sim(xx.copy(), yy.copy(), v[0].copy(), v[1].copy(), v[2].copy(), np.full(64, 0.5),
                 Material(mu_surf=0.3), integrator=integ, L=8.4, gravity=(0.1, -0.5))
    s.advance(3000)
    out.append((f"free gravity {integ}", sha(s)))
    print(*out[-1], flush=True)

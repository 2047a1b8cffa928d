"""Does a change of the coarse-graining keep the numbers?  The runs of two versions compared
variable by variable.

    python validation/cg_compare.py --base REV

Exports the tree at git revision ``REV`` into a temporary folder (``benchmarks/engine_ab.py``'s
``export``), runs the same short protocols (``run()`` of a planar and an annular cell, both
integrators: the fingerprints' protocol cases) on its ``src/`` and on this tree's, in fresh
processes with their own numba caches, and compares every data variable of the results: the
trajectory and the walls (``final_*``, the wall series and loads, the block times) must be
identical bit for bit; the coarse-grained profiles and the summaries drawn from them may
differ by rounding only (the largest difference relative to the variable's largest value, at
most ``--rtol``, 1e-12).  Prints one
line per run and variable that is not identical; exits 1 if a check fails.

Measured for the composed coarse-graining (ngf.measure.cg) against the samplers' own kernels
before it (6b18a4c): the trajectories identical, the profiles within 4e-15 (see
docs/performance.md §10 and the note of issue 17).
"""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import xarray as xr

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))
from engine_ab import export  # noqa: E402

WORKER = r"""
import sys
from ngf.dem import AnnularCell, PlanarCell, run
from ngf.material import Material
out = sys.argv[1]
mat = Material(mu_surf=0.4)
cells = [PlanarCell(V=1.0, gap=12, width=10, travel_steady=2.0, travel_average=2.0, n_snapshots=8, n_blocks=2),
         AnnularCell(R=10.0, sector=0.25, V=2.5, travel_steady=2.0, travel_average=2.0, n_snapshots=8, n_blocks=2)]
for c in cells:
    for integ in ("verlet", "gear3"):
        run(c, mat, seed=3, integrator=integ).to_netcdf(f"{out}/{c.kind}-{integ}.nc")
"""


def trajectory(name, da):
    """A variable of the trajectory and the walls (must be identical), not of the profiles."""
    return bool({"grain", "record"} & set(da.dims)) or name.startswith(("block_", "transient_block_"))


def produce(src, cache, out):
    out.mkdir(parents=True, exist_ok=True)
    env = dict(os.environ, PYTHONPATH=str(src), NUMBA_CACHE_DIR=str(cache))
    subprocess.run([sys.executable, "-c", WORKER, str(out)], env=env, check=True)
    return sorted(out.glob("*.nc"))


def compare(a, b, rtol):
    """Lines for the variables of ``a`` and ``b`` that differ, and whether all checks pass."""
    lines, ok = [], True
    for name in sorted(set(a.data_vars) | set(b.data_vars)):
        if name not in a or name not in b:
            lines.append(f"  {name}: only in {'this tree' if name in b else 'the base'}")
            ok = False
            continue
        x, y = np.asarray(a[name].values), np.asarray(b[name].values)
        if x.shape != y.shape:
            lines.append(f"  {name}: shape {x.shape} against {y.shape}")
            ok = False
            continue
        floats = x.dtype.kind in "fc"
        if np.array_equal(x, y, equal_nan=floats):
            continue
        if not floats:
            lines.append(f"  {name}: differs")
            ok = False
            continue
        scale = np.nanmax(np.abs(x)) if np.isfinite(x).any() else 0.0
        rel = np.nanmax(np.abs(x - y)) / scale if scale > 0 else np.inf
        profile = not trajectory(name, a[name])
        good = profile and rel <= rtol and np.array_equal(np.isnan(x), np.isnan(y))
        ok &= good
        lines.append(f"  {name}: max |Δ| / max |x| = {rel:.1e}{'' if good else '  FAIL'}"
                     f"{'' if profile else ' (not a profile: must be identical)'}")
    return lines, ok


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--base", required=True, help="git revision to compare against")
    ap.add_argument("--rtol", type=float, default=1e-12)
    ap.add_argument("--work", help="keep the exported tree, caches and runs in this folder (default: a temporary one)")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(args.work or tmp)
        (tmp / "base").mkdir(parents=True, exist_ok=True)
        base = produce(export(args.base, tmp / "base"), tmp / "cache-base", tmp / "out-base")
        this = produce(ROOT / "src", tmp / "cache-this", tmp / "out-this")
        ok = True
        for pa, pb in zip(base, this):
            with xr.open_dataset(pa) as a, xr.open_dataset(pb) as b:
                lines, good = compare(a.load(), b.load(), args.rtol)
            ok &= good
            print(f"{pa.stem}: {'identical' if not lines else 'differs'}" + "".join("\n" + s for s in lines))
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()

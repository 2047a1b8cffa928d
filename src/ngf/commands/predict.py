"""``ngf predict``: the paper's calibrated NGF model in annular cells, no DEM.

For a surface friction of Table 2 and one or more inner radii ``R`` (outer
radius ``Ro = Ro_factor * R``) it solves the NGF equation with the published
``A, mu_s, mu0, b, C``, either at a given inner-wall stress ratio
(``--mu-wall``) or at the stress ratio that makes the inner wall move at
``--V`` (a root-find; the default, ``V = 2.5`` as in the paper's annular runs).

Writes into ``--out DIR``:

* ``profile_R<R>.csv`` -- columns ``r, mu, g, g_loc, I, v`` on the solver grid
  (``#`` lines first: units and inputs);
* ``summary.csv`` -- one row per ``R``;
* ``mu_I.png`` -- mu against I (log axis): the local law and each annulus, as
  the paper's Fig. 5;
* ``velocity.png`` -- the velocity profiles ``v(r - R)``, linear and log.

Every input is checked, and every solve done, before ``DIR`` is created, so
bad input (exit status 2) leaves nothing behind; each file is written
atomically.
"""
from __future__ import annotations

import io
from pathlib import Path

from ngf.commands.common import add_output_flags
from ngf.errors import ParameterError, check_choice, check_number

COLUMNS = ("r", "mu", "g", "g_loc", "I", "v")
I_WINDOW = (5e-4, 5e-2)  # the paper's calibration window (shaded in mu_I.png)


def register(sub):
    p = sub.add_parser("predict", help="NGF prediction with the paper's Table 2 (no DEM)",
                       description=__doc__.splitlines()[0])
    p.add_argument("--mu-surf", type=float, required=True,
                   help="surface friction, one of Table 2: 0.8 0.4 0.2 0.1 0.05 0.025 0")
    p.add_argument("--radius", "--R", dest="R", type=float, nargs="+", default=[25.0, 50.0, 100.0],
                   help="inner wall radii [d] (default 25 50 100)")
    p.add_argument("--ro-factor", "--Ro-factor", dest="Ro_factor", type=float, default=3.0,
                   help="outer radius Ro = factor * R (default 3)")
    drive = p.add_mutually_exclusive_group()
    drive.add_argument("--wall-speed", "--V", dest="V", type=float, default=None,
                       help="inner-wall speed [d sqrt(P_w/m)]; mu_wall is solved for (default 2.5)")
    drive.add_argument("--mu-wall", type=float, nargs="+", default=None,
                       help="inner-wall stress ratio S_w/P_w instead of --V (one value, or one per R)")
    p.add_argument("--bc", default="dirichlet", help="fluidity wall condition: dirichlet | neumann (default dirichlet)")
    p.add_argument("--amplitude", "--A", dest="A", type=float, default=None,
                   help="nonlocal amplitude A instead of the published one (default: Table 2's)")
    p.add_argument("--n", type=int, default=None, help="solver grid nodes (default: converged grid)")
    p.add_argument("--out", required=True, help="output folder (created)")
    add_output_flags(p, quiet="no summary on stdout")
    p.set_defaults(func=main)


def _check_out(out):
    from ngf.io import check_folder_writable

    return check_folder_writable(out)


def _validate(args):
    from ngf import published

    rec = published.record(args.mu_surf)
    loc = published.local_rheology(args.mu_surf)
    A = rec["A"] if args.A is None else check_number("A", args.A, 0.0, None, lo_open=True)
    Rs = [check_number("R", R, 0.0, None, lo_open=True) for R in args.R]
    if len(set(Rs)) != len(Rs):
        raise ParameterError(f"R = {args.R!r}: radii must be distinct")
    f = check_number("Ro_factor", args.Ro_factor, 1.0, None, lo_open=True)
    bc = check_choice("bc", args.bc, ("dirichlet", "neumann"))
    n = None if args.n is None else check_number("n", args.n, 3, 10**7, integer=True)
    if args.mu_wall is not None:
        mw = [check_number("mu_wall", x, 0.0, None, lo_open=True) for x in args.mu_wall]
        if len(mw) == 1:
            mw = mw * len(Rs)
        elif len(mw) != len(Rs):
            raise ParameterError(f"mu_wall = {args.mu_wall!r}: give one value or one per R ({len(Rs)})")
        V = None
    else:
        mw = None
        V = check_number("V", 2.5 if args.V is None else args.V, 0.0, None, lo_open=True)
    out = _check_out(args.out)
    return rec, loc, A, Rs, f, bc, n, mw, V, out


def _solve_all(loc, A, Rs, f, bc, n, mw, V):
    from ngf.continuum import solve_annular, solve_annular_velocity

    sols = []
    for i, R in enumerate(Rs):
        if mw is None:
            s = solve_annular_velocity(R, f * R, V, loc, A, bc=bc, n=n)
            if not s.success:
                raise ParameterError(f"V = {V!r}: no inner-wall stress gives this speed for R = {R:g} "
                                     f"({s.message})")
        else:
            s = solve_annular(R, f * R, mw[i], loc, A, bc=bc, n=n)
            if not s.success:
                raise ParameterError(f"mu_wall = {mw[i]!r}: the NGF solve failed for R = {R:g} ({s.message})")
        sols.append(s)
    return sols


def _header(meta):
    lines = ["# ngf predict: NGF with the paper's Table 2 (no DEM)",
             "# units: d = 1 (mean grain diameter), m = 1 (mean grain mass), P_w = 1 (wall pressure); "
             "time sqrt(m/P_w)"]
    lines += [f"# {k} = {v}" for k, v in meta.items()]
    return "\n".join(lines) + "\n"


def _csv(sol, meta):
    import numpy as np

    buf = io.StringIO()
    buf.write(_header(meta))
    np.savetxt(buf, sol.table(COLUMNS), fmt="%.10g", delimiter=",", header=",".join(COLUMNS),
               comments="")
    return buf.getvalue()


def _summary_csv(rows):
    keys = list(rows[0])
    out = [",".join(keys)]
    for r in rows:
        out.append(",".join(f"{r[k]:.10g}" if isinstance(r[k], float) else str(r[k]) for k in keys))
    return "\n".join(out) + "\n"


def _figures(loc, sols, title):
    """PNG bytes of (mu_I, velocity), drawn with the Agg canvas (no pyplot state)."""
    import numpy as np
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    colors = ["tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown"]
    fig = Figure(figsize=(5.5, 4.2), dpi=120)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    Igrid = np.geomspace(1e-5, 1.0, 400)
    ax.axvspan(*I_WINDOW, color="0.93", zorder=0, label="calibration window")
    ax.plot(Igrid, loc.mu(Igrid), "k--", lw=1.5, label="local (planar) $\\mu_{loc}(I)$")
    for i, s in enumerate(sols):
        m = s.I > 1e-5
        ax.plot(s.I[m], s.mu[m], color=colors[i % len(colors)], lw=1.8,
                label=f"NGF, R = {s.info['R']:g}d")
    ax.set_xscale("log")
    ax.set_xlim(1e-5, 1.0)
    ax.set_xlabel("inertial number $I$")
    ax.set_ylabel("stress ratio $\\mu$")
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=8, loc="upper left")
    fig.tight_layout()
    b1 = io.BytesIO()
    fig.savefig(b1, format="png")

    fig = Figure(figsize=(9, 3.8), dpi=120)
    FigureCanvasAgg(fig)
    a1, a2 = fig.subplots(1, 2)
    for i, s in enumerate(sols):
        c = colors[i % len(colors)]
        x = s.r - s.info["R"]
        a1.plot(x, s.v, color=c, label=f"R = {s.info['R']:g}d")
        m = s.v > 0
        a2.plot(x[m], s.v[m], color=c)
    Vmax = max(float(s.V) for s in sols)

    def reach(frac):  # largest r - R where some profile still has v > frac * V
        return max(float(np.max((s.r - s.info["R"])[s.v > frac * s.V], initial=1.0)) for s in sols)

    a1.set_xlabel("$(r - R)/d$")
    a1.set_ylabel("$v_\\theta$  [$d\\sqrt{P_w/m}$]")
    a1.set_xlim(0, reach(1e-2))
    a1.set_ylim(0, 1.05 * Vmax)
    a1.legend(fontsize=8)
    a2.set_yscale("log")
    a2.set_xlabel("$(r - R)/d$")
    a2.set_ylabel("$v_\\theta$ (log)")
    a2.set_xlim(0, reach(1e-8))
    a2.set_ylim(1e-8 * Vmax, 2 * Vmax)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    b2 = io.BytesIO()
    fig.savefig(b2, format="png")
    return b1.getvalue(), b2.getvalue()


def _write_bytes(path, data):
    from ngf.io import atomic_path

    with atomic_path(path) as tmp:
        Path(tmp).write_bytes(data)


def main(args):
    from ngf import __version__
    from ngf.io import write_text

    rec, loc, A, Rs, f, bc, n, mw, V, out = _validate(args)
    sols = _solve_all(loc, A, Rs, f, bc, n, mw, V)
    title = (f"$\\mu_{{surf}}$ = {rec['mu_surf']:g}: A = {A:g}, $\\mu_s$ = {rec['mu_s']:g}, "
             f"$\\mu_0$ = {rec['mu0']:g}, b = {rec['b']:g}, C = {rec['C']:g} ({bc})")
    png_mu, png_v = _figures(loc, sols, title)

    files = {}
    rows = []
    for s in sols:
        R = s.info["R"]
        meta = {"ngf_version": __version__, "mu_surf": rec["mu_surf"], "A": A, "mu_s": loc.mu_s,
                "mu0": loc.mu0, "b": loc.b, "C": loc.C, "bc": bc, "R": R, "Ro": s.info["Ro"],
                "mu_wall": repr(s.info["mu_wall"]), "V": repr(s.V), "n": s.info["n"],
                "status": s.status, "message": s.message}
        files[f"profile_R{R:g}.csv"] = _csv(s, meta)
        rows.append({"R": R, "Ro": s.info["Ro"], "mu_wall": float(s.info["mu_wall"]), "V": float(s.V),
                     "I_wall": float(s.I[0]), "mu_surf": rec["mu_surf"], "A": A, "bc": bc,
                     "n": s.info["n"], "status": s.status})
    files["summary.csv"] = _summary_csv(rows)

    out.mkdir(parents=True, exist_ok=True)
    for name, text in files.items():
        write_text(out / name, text)
    _write_bytes(out / "mu_I.png", png_mu)
    _write_bytes(out / "velocity.png", png_v)
    if args.json:
        import json

        print(json.dumps({"out": str(out), "files": sorted(files) + ["mu_I.png", "velocity.png"], "rows": rows}))
    elif not args.quiet:
        for r in rows:
            print(f"R = {r['R']:g}, Ro = {r['Ro']:g}: mu_wall = {r['mu_wall']:.6g}, V = {r['V']:.6g}, "
                  f"I(R) = {r['I_wall']:.4g} (A = {A:g}, {bc}, n = {r['n']})")
        print(f"wrote {len(files) + 2} files to {out}")
    return 0



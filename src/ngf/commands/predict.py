"""``ngf predict``: a calibrated NGF model in any of its geometries, and beside a DEM run.

The constants are the paper's Table 2 row of ``--mu-surf`` by default, or a calibration of
one's own (``--constants``: a result folder of ``ngf reproduce --results``, a campaign's
``results.json`` or the JSON of ``ngf fit A``; :func:`ngf.prediction.load_constants`).

Geometries (``--geometry``; :mod:`ngf.prediction` for their statics):

* ``annular`` (default): inner radii ``--radius`` (outer ``Ro = --ro-factor × R``), at a
  given inner-wall stress ratio (``--mu-wall``) or at the one that makes the inner wall move at
  ``--wall-speed`` (a root-find; default V = 2.5 as in the paper's annular runs);
* ``gravity-shear``: planar shear under gravity, gap ``--gap`` between the walls' surfaces,
  the layer's weight ``--weight`` (P_w), the top wall driven at ``--wall-speed`` (default 1; a
  root-find of its shear stress) or at the stress ratio ``--mu-wall`` (τ/P_w);
* ``chute``: widths ``--chute-width`` at the walls' stress ratio ``--mu-wall`` (required), with
  the flow threshold of the dynamic form of NGF for each width (the steady equation flows for
  any μ_w > μ_s; :func:`ngf.continuum.chute_threshold`).

Writes into ``--out DIR`` ``profile_<cell>.csv`` (columns ``r, mu, g, g_loc, I, v`` on the
solver grid: ``r`` the radius or the height above the fixed wall's centre line), ``summary.csv``
(one row per cell), ``mu_I.png`` and ``velocity.png``.

``--compare RUN.nc`` predicts a DEM run instead, from its own measured wall loads and pressure
(nothing fitted), with the constants, the paper's row of the run's friction and the local law
alone, beside the run's own best-fit A; writes ``comparison.md`` (the verdict in words),
``comparison.json``, ``comparison.csv`` (the DEM profile and each prediction at its points) and
``comparison.png`` (the velocity in log scale, DEM with its errors, and I).

Every input is checked, and every solve done, before ``DIR`` is created, so bad input (exit
status 2) leaves nothing behind; each file is written atomically.
"""
from __future__ import annotations

import io
import math
from pathlib import Path

from ngf.commands.common import add_output_flags
from ngf.errors import ParameterError, check_choice, check_number
from ngf.prediction import GEOMETRIES, I_MAX
from ngf.published import I_WINDOW

COLUMNS = ("r", "mu", "g", "g_loc", "I", "v")
COLORS = ["tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown"]


def register(sub):
    p = sub.add_parser("predict", help="NGF prediction with the paper's Table 2 or a calibration of your own, "
                                       "in any geometry, beside a DEM run if given",
                       description=__doc__.splitlines()[0])
    p.add_argument("--constants", default=None,
                   help="a calibration: result folder, campaign results.json or `ngf fit A` JSON (default: the "
                        "paper's Table 2 row of --mu-surf)")
    p.add_argument("--mu-surf", type=float, default=None,
                   help="surface friction: the paper's Table 2 row (one of 0.8 0.4 0.2 0.1 0.05 0.025 0), or the "
                        "material of a results.json with several (default: none)")
    p.add_argument("--geometry", default=None,
                   help="annular | gravity-shear | chute (default annular; with --compare, the run's)")
    p.add_argument("--radius", "--R", dest="R", type=float, nargs="+", default=[25.0, 50.0, 100.0],
                   help="annular: inner wall radii [d] (default 25 50 100)")
    p.add_argument("--ro-factor", "--Ro-factor", dest="Ro_factor", type=float, default=3.0,
                   help="annular: outer radius Ro = factor * R (default 3)")
    p.add_argument("--gap", type=float, default=60.0,
                   help="gravity-shear: gap between the walls' surfaces [d] (default 60)")
    p.add_argument("--weight", type=float, default=1.0,
                   help="gravity-shear: the layer's weight per unit length [P_w] (default 1)")
    p.add_argument("--chute-width", "--W", dest="W", type=float, nargs="+", default=[10.0, 20.0, 40.0, 80.0],
                   help="chute: widths between the walls' surfaces [d] (default 10 20 40 80)")
    drive = p.add_mutually_exclusive_group()
    drive.add_argument("--wall-speed", "--V", dest="V", type=float, default=None,
                       help="annular, gravity-shear: the driven wall's speed [d sqrt(P_w/m)]; its stress is solved "
                            "for (default 2.5 annular, 1 gravity-shear)")
    drive.add_argument("--mu-wall", type=float, nargs="+", default=None,
                       help="the driven wall's stress ratio instead of --V (annular: one value or one per R; "
                            "gravity-shear: tau/P_w; chute: required, the walls' tau_w/P_w) (default none)")
    p.add_argument("--bc", default="dirichlet", help="fluidity wall condition: dirichlet | neumann (default dirichlet)")
    p.add_argument("--amplitude", "--A", dest="A", type=float, default=None,
                   help="nonlocal amplitude A instead of the constants' (default: the constants')")
    p.add_argument("--n", type=int, default=None,
                   help="solver grid nodes (default: converged grid; --compare always uses it)")
    p.add_argument("--compare", default=None, help="a DEM run file (.nc) to predict and compare with (default none)")
    p.add_argument("--pressure", default="statics",
                   help="with --compare: statics (the measured wall pressure and packing fraction) | measured "
                        "(the run's pressure profile) (default statics)")
    p.add_argument("--i-max", type=float, default=I_MAX,
                   help=f"with --compare: the largest I scored (default {I_MAX:g}, the calibration window's top)")
    p.add_argument("--i-min", type=float, default=0.0,
                   help="with --compare: a lower bound of the I scored beside the noise floor (5e-4: the calibration "
                        "window's bottom) (default 0: the floor alone)")
    p.add_argument("--out", required=True, help="output folder (created)")
    add_output_flags(p, quiet="no summary on stdout")
    p.set_defaults(func=main)


# -- inputs ------------------------------------------------------------------------------------
def _constants(args, run=None):
    """The calibration to predict with; with a run to compare with and no --mu-surf, the run's
    material picks it."""
    from ngf.prediction import load_constants, paper_constants

    mu = args.mu_surf
    if mu is None and run is not None:
        mu = float(run.attrs["material_mu_surf"])
    if args.constants is None:
        if mu is None:
            raise ParameterError("mu_surf = None: give the paper's Table 2 row to predict with (--mu-surf), "
                                 "or --constants")
        c = paper_constants(mu)
    else:
        c = load_constants(args.constants, mu, label=f"ours ({args.constants})")
    if args.A is not None:
        c = c.with_A(check_number("A", args.A, 0.0, None, lo_open=True), c.label + ", A given")
    return c


def _open_run(path):
    from ngf.commands.common import read_run

    ds = read_run(path, "compare")
    kind = ds.attrs.get("cell_kind")
    if kind not in GEOMETRIES:
        raise ParameterError(f"compare = {str(path)!r}: a run of the {kind} cell; NGF predicts runs of "
                             f"{', '.join(GEOMETRIES)}")
    if "block" not in ds.dims:
        raise ParameterError(f"compare = {str(path)!r}: the run has no complete window")
    return ds


def _validate(args):
    from ngf.io import check_folder_writable

    bc = check_choice("bc", args.bc, ("dirichlet", "neumann"))
    n = None if args.n is None else check_number("n", args.n, 3, 10**7, integer=True)
    geometry = None if args.geometry is None else check_choice("geometry", args.geometry, GEOMETRIES)
    run = None
    if args.compare is not None:
        run = _open_run(args.compare)
        if geometry is not None and geometry != run.attrs["cell_kind"]:
            raise ParameterError(f"geometry = {geometry!r}: the run {args.compare!r} is of the "
                                 f"{run.attrs['cell_kind']} cell")
        geometry = run.attrs["cell_kind"]
        check_choice("pressure", args.pressure, ("statics", "measured"))
        check_number("i_max", args.i_max, 0.0, None, lo_open=True)
        check_number("i_min", args.i_min, 0.0, args.i_max, hi_open=True)
    geometry = geometry or "annular"
    c = _constants(args, run)
    out = check_folder_writable(args.out)
    return c, geometry, bc, n, run, out


def _drive(args, count, V_default):
    """(stress ratios or None, V or None) of the driven wall, one ratio per cell."""
    if args.mu_wall is not None:
        mw = [check_number("mu_wall", x, 0.0, None, lo_open=True) for x in args.mu_wall]
        if len(mw) == 1:
            mw = mw * count
        elif len(mw) != count:
            raise ParameterError(f"mu_wall = {args.mu_wall!r}: give one value or one per cell ({count})")
        return mw, None
    return None, check_number("V", V_default if args.V is None else args.V, 0.0, None, lo_open=True)


# -- the solves --------------------------------------------------------------------------------
def _annuli(args, c, bc, n):
    from ngf.continuum import solve_annular, solve_annular_velocity

    Rs = [check_number("R", R, 0.0, None, lo_open=True) for R in args.R]
    if len(set(Rs)) != len(Rs):
        raise ParameterError(f"R = {args.R!r}: radii must be distinct")
    f = check_number("Ro_factor", args.Ro_factor, 1.0, None, lo_open=True)
    mw, V = _drive(args, len(Rs), 2.5)
    cells = []
    for i, R in enumerate(Rs):
        if mw is None:
            s = solve_annular_velocity(R, f * R, V, c.rheology, c.A, bc=bc, n=n)
            if not s.success:
                raise ParameterError(f"V = {V!r}: no inner-wall stress gives this speed for R = {R:g} ({s.message})")
        else:
            s = solve_annular(R, f * R, mw[i], c.rheology, c.A, bc=bc, n=n)
            if not s.success:
                raise ParameterError(f"mu_wall = {mw[i]!r}: the NGF solve failed for R = {R:g} ({s.message})")
        meta = {"R": R, "Ro": s.info["Ro"], "mu_wall": repr(s.info["mu_wall"]), "V": repr(s.V)}
        row = {"R": R, "Ro": s.info["Ro"], "mu_wall": float(s.info["mu_wall"]), "V": float(s.V),
               "I_wall": float(s.I[0])}
        cells.append((f"R{R:g}", f"R = {R:g}d", s, meta, row))
    return cells, "$(r - R)/d$", lambda s: s.r - s.info["R"]


def _gravity_shear(args, c, bc, n):
    from scipy.optimize import brentq

    from ngf.prediction import Flow, solve

    gap = check_number("gap", args.gap, 0.0, None, lo_open=True)
    weight = check_number("weight", args.weight, 0.0, None)
    mw, V = _drive(args, 1, 1.0)

    def at(tau):
        return solve(Flow.gravity_shear(gap, tau, weight), c.rheology, c.A, bc, n)

    if mw is not None:
        tau = mw[0]
    else:
        lo = c.rheology.mu_s * 1.0 + 1e-9
        hi = max(2 * lo, 0.05)
        while at(hi).V < V:
            hi *= 2
            if hi > 1e3:
                raise ParameterError(f"V = {V!r}: no top-wall stress up to 1000 P_w drives the layer at this speed")
        tau = brentq(lambda t: at(t).V - V, lo, hi, xtol=1e-12, rtol=1e-10)
    s = at(tau)
    if not s.success:
        raise ParameterError(f"mu_wall = {tau!r}: the NGF solve failed ({s.message})")
    meta = {"gap": gap, "weight": weight, "mu_wall": repr(tau), "V": repr(float(s.v[-1]))}
    row = {"gap": gap, "weight": weight, "mu_wall": float(tau), "V": float(s.v[-1]), "I_wall": float(s.I[-1])}
    return [(f"H{gap:g}", f"gap {gap:g}d, weight {weight:g}", s, meta, row)], "$y/d$ (above the fixed wall's centres)", \
        lambda s: s.r


def _chutes(args, c, bc, n):
    from ngf.prediction import Flow, chute_threshold, critical_width, solve

    if args.V is not None:
        raise ParameterError(f"V = {args.V!r}: a chute has no driving wall; give the walls' stress ratio --mu-wall")
    if args.mu_wall is None:
        raise ParameterError("mu_wall = None: a chute needs the walls' stress ratio tau_w/P_w (--mu-wall)")
    Ws = [check_number("W", W, 2.0, None) for W in args.W]
    if len(set(Ws)) != len(Ws):
        raise ParameterError(f"W = {args.W!r}: widths must be distinct")
    mw, _ = _drive(args, len(Ws), None)
    mu_s, A = c.rheology.mu_s, c.A
    cells, widths = [], {}
    for W, m in zip(Ws, mw):
        s = solve(Flow.chute(W, m), c.rheology, A, bc, n)
        if not s.success:
            raise ParameterError(f"mu_wall = {m!r}: the NGF solve failed for W = {W:g} ({s.message})")
        crit = {b: chute_threshold(W, mu_s, A, b) for b in ("neumann", "dirichlet")}
        # the width below which this mu_w keeps the chute at rest (dynamic NGF, Neumann walls)
        Wc = widths.setdefault(m, critical_width(m, mu_s, A))
        meta = {"W": W, "mu_wall": repr(m), "V": repr(s.V), "mu_w_crit_neumann": repr(crit["neumann"]),
                "mu_w_crit_dirichlet": repr(crit["dirichlet"])}
        row = {"W": W, "mu_wall": m, "V": float(s.V), "I_wall": float(s.I[0]),
               "mu_w_crit_neumann": crit["neumann"], "mu_w_crit_dirichlet": crit["dirichlet"],
               "flows_dynamic": bool(m > crit["neumann"]), "W_crit": Wc}
        cells.append((f"W{W:g}", f"W = {W:g}d", s, meta, row))
    return cells, "$x/d$ (from a wall's centres)", lambda s: s.r


# -- files -------------------------------------------------------------------------------------
def _header(meta, what):
    lines = [f"# ngf predict: {what}",
             "# units: d = 1 (mean grain diameter), m = 1 (mean grain mass), P_w = 1 (wall pressure); "
             "time sqrt(m/P_w)"]
    lines += [f"# {k} = {v}" for k, v in meta.items()]
    return "\n".join(lines) + "\n"


def _csv(sol, meta, what):
    import numpy as np

    buf = io.StringIO()
    buf.write(_header(meta, what))
    np.savetxt(buf, sol.table(COLUMNS), fmt="%.10g", delimiter=",", header=",".join(COLUMNS), comments="")
    return buf.getvalue()


def _summary_csv(rows):
    keys = list(rows[0])
    out = [",".join(keys)]
    for r in rows:
        out.append(",".join(f"{r[k]:.10g}" if isinstance(r[k], float) else str(r[k]) for k in keys))
    return "\n".join(out) + "\n"


def _png(fig):
    b = io.BytesIO()
    fig.savefig(b, format="png")
    return b.getvalue()


def _new_figure(size):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=size, dpi=120)
    FigureCanvasAgg(fig)
    return fig


def _figures(loc, cells, title, xlabel, xof):
    """PNG bytes of (mu_I, velocity), drawn with the Agg canvas (no pyplot state)."""
    import numpy as np

    fig = _new_figure((5.5, 4.2))
    ax = fig.add_subplot()
    Igrid = np.geomspace(1e-5, 1.0, 400)
    ax.axvspan(*I_WINDOW, color="0.93", zorder=0, label="calibration window")
    ax.plot(Igrid, loc.mu(Igrid), "k--", lw=1.5, label="local (planar) $\\mu_{loc}(I)$")
    for i, (_, label, s, _, _) in enumerate(cells):
        m = s.I > 1e-5
        ax.plot(s.I[m], s.mu[m], ".", ms=1.5, color=COLORS[i % len(COLORS)], label=f"NGF, {label}")
    ax.set_xscale("log")
    ax.set_xlim(1e-5, 1.0)
    ax.set_xlabel("inertial number $I$")
    ax.set_ylabel("stress ratio $\\mu$")
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=8, loc="upper left")
    fig.tight_layout()
    png_mu = _png(fig)

    fig = _new_figure((9, 3.8))
    a1, a2 = fig.subplots(1, 2)
    Vmax = max(float(np.max(s.v)) for _, _, s, _, _ in cells) or 1.0
    for i, (_, label, s, _, _) in enumerate(cells):
        col = COLORS[i % len(COLORS)]
        x = xof(s)
        a1.plot(x, s.v, color=col, label=label)
        m = s.v > 0
        a2.plot(x[m], s.v[m], color=col)
    a1.set_xlabel(xlabel)
    a1.set_ylabel("$v$  [$d\\sqrt{P_w/m}$]")
    a1.set_ylim(0, 1.05 * Vmax)
    a1.legend(fontsize=8)
    a2.set_yscale("log")
    a2.set_xlabel(xlabel)
    a2.set_ylabel("$v$ (log)")
    a2.set_ylim(1e-8 * Vmax, 2 * Vmax)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    return png_mu, _png(fig)


def _write_bytes(path, data):
    from ngf.io import atomic_path

    with atomic_path(path) as tmp:
        Path(tmp).write_bytes(data)


def _title(c, bc):
    r = c.rheology
    return (f"{c.label}: A = {c.A:.3g}, $\\mu_s$ = {r.mu_s:.4g}, $\\mu_0$ = {r.mu0:.4g}, b = {r.b:.3g}, "
            f"C = {r.C:.3g} ({bc})")


def main(args):
    c, geometry, bc, n, run, out = _validate(args)
    if run is not None:
        return _compare(args, c, bc, run, out)
    from ngf import __version__
    from ngf.io import write_text

    make = {"annular": _annuli, "gravity-shear": _gravity_shear, "chute": _chutes}[geometry]
    cells, xlabel, xof = make(args, c, bc, n)
    png_mu, png_v = _figures(c.rheology, cells, _title(c, bc), xlabel, xof)
    files, rows = {}, []
    base = {"ngf_version": __version__, "geometry": geometry, "constants": c.label, "mu_surf": c.mu_surf,
            "A": c.A, "mu_s": c.rheology.mu_s, "mu0": c.rheology.mu0, "b": c.rheology.b, "C": c.rheology.C, "bc": bc}
    for tag, _, s, meta, row in cells:
        m = {**base, **meta, "n": s.info["n"], "status": s.status, "message": s.message}
        files[f"profile_{tag}.csv"] = _csv(s, m, f"NGF with {c.label} ({geometry}, no DEM)")
        rows.append({**row, "mu_surf": c.mu_surf, "A": c.A, "bc": bc, "n": s.info["n"], "status": s.status})
    files["summary.csv"] = _summary_csv(rows)
    out.mkdir(parents=True, exist_ok=True)
    for name, text in files.items():
        write_text(out / name, text)
    _write_bytes(out / "mu_I.png", png_mu)
    _write_bytes(out / "velocity.png", png_v)
    if args.json:
        import json

        from ngf.prediction import jsonable

        print(json.dumps(jsonable({"out": str(out), "geometry": geometry, "constants": c.as_dict(),
                                 "files": sorted(files) + ["mu_I.png", "velocity.png"], "rows": rows})))
    elif not args.quiet:
        for r in rows:
            print(_row_line(geometry, r, c, bc))
        print(f"wrote {len(files) + 2} files to {out}")
    return 0


def _row_line(geometry, r, c, bc):
    tail = f"(A = {c.A:g}, {bc}, n = {r['n']})"
    if geometry == "annular":
        return (f"R = {r['R']:g}, Ro = {r['Ro']:g}: mu_wall = {r['mu_wall']:.6g}, V = {r['V']:.6g}, "
                f"I(R) = {r['I_wall']:.4g} {tail}")
    if geometry == "gravity-shear":
        return (f"gap {r['gap']:g}, weight {r['weight']:g}: mu_wall = {r['mu_wall']:.6g}, V = {r['V']:.6g}, "
                f"I at the top wall = {r['I_wall']:.4g} {tail}")
    flows = "flows" if r["flows_dynamic"] else "stops (at rest it is stable)"
    wc = ("every width flows" if r["W_crit"] == 0 else "no width flows (mu_wall <= mu_s)" if math.isinf(r["W_crit"])
          else f"it stops below W = {r['W_crit']:.3g} at this mu_wall" if math.isfinite(r["W_crit"])
          else "its critical width is beyond 10^4 d")
    return (f"W = {r['W']:g}: mu_wall = {r['mu_wall']:.4g}, centre speed {r['V']:.4g}; flow threshold of the dynamic "
            f"NGF mu_w,c = {r['mu_w_crit_neumann']:.4g} (g' = 0 at the walls; {r['mu_w_crit_dirichlet']:.4g} with "
            f"g = 0): {flows}; {wc} {tail}")


# -- the comparison with a DEM run -------------------------------------------------------------
def _compare(args, c, bc, run, out):
    import json

    from ngf.io import write_text
    from ngf.prediction import jsonable, as_json, compare, paper_constants, verdict

    consts = [c]
    mu_run = float(run.attrs.get("material_mu_surf", math.nan))
    if c.source != "paper":
        try:
            consts.append(paper_constants(mu_run))
        except ParameterError:
            pass                          # no Table 2 row for this friction
    res = compare(run, consts, bc=bc, I_max=args.i_max, pressure=args.pressure, I_min=args.i_min)
    words = verdict(res)
    # how far the first calibration's misfit moves between consecutive stretches of the run: the
    # reliability of the scores above (a drift, or a spread as large as a difference, says so)
    from ngf.campaign.predictions import against_window

    settings = {"bc": bc, "i_max": args.i_max, "i_min": args.i_min, "pressure": args.pressure}
    windows = against_window(run, consts, settings)
    scored = [w for w in windows if w.get("rms_lnI") is not None and w.get("flows") is not False
              and math.isfinite(w["rms_lnI"])]
    if len(scored) >= 2:
        rms = [w["rms_lnI"] for w in scored]
        starts = ", ".join(format(w["start"], ".0f") for w in scored)
        words += (f"\n  {c.label}'s rms ln I in consecutive half windows (from "
                  f"{starts}): {', '.join(f'{r:.2f}' for r in rms)} — "
                  f"differences of rms below {max(rms) - min(rms):.2f} are within this run's own scatter")
    note = ""
    if math.isfinite(c.mu_surf) and not math.isclose(c.mu_surf, mu_run):
        note = (f"warning: the constants are those of mu_surf = {c.mu_surf:g}, the run's material has "
                f"mu_surf = {mu_run:g}\n")
    if "steady" in run and not int(run["steady"]):
        note += ("warning: the run's window did not pass its stationarity test: the prediction is scored on a "
                 "transient (a longer --travel-steady, or --steady test)\n")
    doc = as_json(res)
    doc.update(jsonable({"run": str(args.compare), "mu_surf": mu_run, "constants": [k.as_dict() for k in consts],
                         "run_steady": bool(int(run["steady"])) if "steady" in run else None,
                         "against_window": windows}))
    files = {"comparison.md": f"# ngf predict --compare {args.compare}\n\n{note}```\n{words}\n```\n",
             "comparison.json": json.dumps(doc, indent=1, allow_nan=False),
             "comparison.csv": _comparison_csv(res)}
    from ngf.campaign.predictions import figure_data
    from ngf.report.predictions import comparison_figure

    png = comparison_figure(figure_data(res), res["geometry"], f"{Path(args.compare).name}: {res['flow']}")
    out.mkdir(parents=True, exist_ok=True)         # everything is made before anything is written
    for name, text in files.items():
        write_text(out / name, text)
    _write_bytes(out / "comparison.png", png)
    if args.json:
        print(json.dumps(doc))
    elif not args.quiet:
        print(note + words)
        print(f"wrote 4 files to {out}")
    return 0


def _comparison_csv(res):
    import numpy as np

    p, sel = res["profile"], res["selected"]
    cols = {"x": p["x"], "I_dem": p["I"], "I_floor": p["I_floor"], "v_dem": p["v"], "v_err": p["v_err"],
            "scored": sel.astype(float)}
    for label, s in res["curves"].items():
        key = label.split(" (")[0].replace(" ", "_")
        cols[f"I_{key}"] = np.interp(p["x"], s.r, s.I)
        cols[f"v_{key}"] = np.interp(p["x"], s.r, s.v)
    buf = io.StringIO()
    buf.write(f"# ngf predict --compare: {res['flow']} ({res['bc']} walls); scored = 1 where the point is scored\n")
    np.savetxt(buf, np.column_stack(list(cols.values())), fmt="%.8g", delimiter=",", header=",".join(cols),
               comments="")
    return buf.getvalue()

"""Error bars that hold: A's interval against independent samples.

Table 2's A carries an interval made from the blocks of one window of one run per annulus.
This study runs the study's three annuli again from independent loose starts (other seeds) at
mu_surf = 0.4 and 0, refits A per seed set with the committed planar law of the row, and
compares the spread of A across seeds with the intervals each seed prints: their coverage.

    python validation/intervals.py run --out DIR [--seeds 0 1 2 3] [--workers 2]   # the DEM runs
    python validation/intervals.py summarise --runs DIR   # run files -> intervals/runs/*.npz
    python validation/intervals.py analyse                # from the summaries alone

``run`` executes the annular runs of ``validation/table2/<row>/campaign.toml`` with the
campaign's seed replaced (seed 0 is the committed run itself).  ``summarise`` keeps of each
run what A and any of its intervals need, per block of its window: the signed shear rate,
sigma_rt and P on the radial grid 2 d or more from either wall where the window's I lies
within a decade of the calibration range, and the block's wall stress and outer radius
(float32; ``runs/index.json`` records each run's specification, cost and checksum; the
summaries of runs not in ``--runs`` are kept, so that runs made in other sessions add up).
``analyse`` writes ``summary.json``, ``summary.md`` and the figures from those summaries.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent
HERE = ROOT / "intervals"
RUNS = HERE / "runs"
ROWS = ("musurf0p4", "musurf0")
#: points kept in a summary: the window's I within this factor of the calibration range.
#: Checked on the 12 runs of seeds 1 and 2 (their run files against their summaries, A of each
#: annulus alone, 6 batches): the same A to 1.2e-8 relative, the float32 rounding.
MARGIN = 10.0


def _campaign(tag):
    from ngf.campaign import Campaign

    return Campaign.load(ROOT / "table2" / tag / "campaign.toml")


def specs(seeds, kind="annular"):
    """The study's runs of ``kind`` in both rows with the campaign seed replaced by each seed."""
    out = []
    for tag in ROWS:
        for s in _campaign(tag).runs():
            if s["kind"] == kind:
                out += [(tag, k, {**s, "seed": int(k)}) for k in seeds]
    return out


def cmd_run(args):
    from ngf.campaign.execute import execute

    todo = specs(args.seeds) + specs(args.planar_seeds, "planar")
    if args.rows:
        todo = [t for t in todo if t[0] in args.rows]
    if args.R:
        todo = [t for t in todo if t[2]["kind"] != "annular" or t[2]["cell"]["R"] in args.R]
    execute([s for _, _, s in todo], args.out, workers=args.workers, progress=True)
    return 0


def summary_of_run(ds, I_range):
    """Per-block arrays of one annular run file (see the module notes): the ``batches`` of its
    calibration profile (:func:`ngf.calibrate.annular_profile`, every block its own batch) at
    the points whose window I lies within MARGIN of the calibration range."""
    from ngf.calibrate import annular_profile

    prof = annular_profile(ds)[0]
    with np.errstate(invalid="ignore"):
        keep = (prof["I"] >= I_range[0] / MARGIN) & (prof["I"] <= I_range[1] * MARGIN)
    b = prof["batches"]
    out = {"r": prof["r"][keep], **{k: b[k][:, keep] for k in ("s", "sigma_rt", "P")},
           "S_w": b["S_w"], "Ro": b["Ro"], "travel_end": ds["block_travel_end"].values}
    return {k: np.asarray(v, np.float32) for k, v in out.items()}


def cmd_summarise(args):
    from ngf.campaign.cache import load_verified, run_path

    RUNS.mkdir(parents=True, exist_ok=True)
    index = []
    # summaries of runs not in ``--runs`` are kept: a later session's runs add to the study
    kept = json.loads((RUNS / "index.json").read_text()) if (RUNS / "index.json").is_file() else []
    for tag, seed, spec in specs(args.seeds):
        path = run_path(args.runs, spec)
        ds = load_verified(path, spec)
        if ds is None:
            print(f"missing: {path.name} ({tag}, R = {spec['cell']['R']:g}, seed {seed})", file=sys.stderr)
            continue
        cal = _campaign(tag).calibration
        summ = summary_of_run(ds, cal["I_range"])
        name = f"{tag}_R{spec['cell']['R']:g}_seed{seed}.npz"
        np.savez_compressed(RUNS / name, **summ)
        from ngf.campaign.analysis import run_stationarity

        index.append({"file": name, "row": tag, "seed": int(seed), "R": float(spec["cell"]["R"]),
                      "run": path.name, "spec": spec, "P_w": float(ds.attrs.get("cell_P_w", 1.0)),
                      "n_grains": int(ds.attrs["n_grains"]), "steps": int(ds.attrs["steps"]),
                      "grain_steps": float(ds.attrs["n_grains"]) * float(ds.attrs["steps"]),
                      "wall_time_s": float(ds.attrs["wall_time_s"]),
                      "window_start_travel": float(ds.attrs.get("window_start_travel", math.nan)),
                      "transient_extensions": int(ds.attrs.get("transient_extensions", 0)),
                      "steady": bool(run_stationarity(ds)["steady"]),
                      "data_sha256": str(ds.attrs.get("data_sha256", ""))})
        print(f"{name}: {summ['r'].size} points, {summ['s'].shape[0]} blocks")
    index = _merged(kept, index, lambda e: e["file"])
    (RUNS / "index.json").write_text(json.dumps(index, indent=1) + "\n")
    from ngf.campaign.analysis import planar_point

    planar = []
    kept = json.loads((RUNS / "planar.json").read_text()) if (RUNS / "planar.json").is_file() else []
    for tag, seed, spec in specs(args.planar_seeds, "planar"):
        ds = load_verified(run_path(args.runs, spec), spec)
        if ds is None:
            print(f"missing: {run_path(args.runs, spec).name} ({tag}, planar V = {spec['cell']['V']:g}, "
                  f"seed {seed})", file=sys.stderr)
            continue
        planar.append({"row": tag, "seed": int(seed), "run": run_path(args.runs, spec).name,
                       "grain_steps": float(ds.attrs["n_grains"]) * float(ds.attrs["steps"]),
                       "wall_time_s": float(ds.attrs["wall_time_s"]), "point": planar_point(ds)})
    planar = _merged(kept, planar, lambda e: (e["row"], e["seed"], e["point"]["V"]))
    (RUNS / "planar.json").write_text(json.dumps(planar, indent=1) + "\n")
    return 0


def _merged(kept, new, key):
    """The entries ``kept`` from earlier summaries with those of ``new`` in place of any of the
    same ``key`` (a run summarised again), the new ones after, in their order."""
    fresh = {key(e) for e in new}
    return [e for e in kept if key(e) not in fresh] + new


# ---------------------------------------------------------------------------- analysis
#: the interval methods compared: (name, interval_method of fit_A, batches of the window)
METHODS = (("bootstrap, 6 batches (Table 2 today)", "t", 6),
           ("jackknife, 6 batches", "jackknife", 6),
           ("jackknife, 12 blocks", "jackknife", 12),
           ("jackknife, 3 batches", "jackknife", 3))
LEVEL = 0.95


def load_summaries():
    index = json.loads((RUNS / "index.json").read_text())
    for e in index:
        with np.load(RUNS / e["file"]) as z:
            e["data"] = {k: np.asarray(z[k], float) for k in z.files}
    return index


def profile(entry, k, part=None):
    """The calibration profile of a summarised run with its window (or the blocks ``part``, a
    slice, of it) in ``k`` batches."""
    from ngf.calibrate import profile_of_batches

    d = entry["data"]
    if part is not None:
        d = {key: (v[part] if v.ndim and key != "r" else v) for key, v in d.items()}
    nb = d["s"].shape[0]
    m = nb // k
    first = nb - k * m

    def merge(a):
        a = a[first:]
        return a.reshape((k, m) + a.shape[1:]).mean(axis=1)

    batches = {key: merge(d[key]) for key in ("s", "sigma_rt", "P", "S_w", "Ro")}
    batches["P_w"] = entry["P_w"]
    base = {"R": entry["R"], "r": d["r"], "batches": batches}
    prof = profile_of_batches(base)
    prof["batches"] = batches
    return prof


def boot_replicates(prof, n_boot, seed):
    """mu_boot, I_boot: the batches resampled with replacement (as ngf.measure does)."""
    from ngf.calibrate import profile_of_batches

    k = prof["batches"]["s"].shape[0]
    rng = np.random.default_rng(seed)
    mb, ib = [], []
    for _ in range(n_boot):
        q = profile_of_batches(prof, rng.integers(0, k, k))
        mb.append(q["mu"])
        ib.append(q["I"])
    return {**prof, "mu_boot": np.array(mb), "I_boot": np.array(ib)}


def fit(loc, profs, cal, method, seed):
    from ngf.calibrate import fit_A

    if method == "t":
        seeds = np.random.SeedSequence(seed).spawn(len(profs))
        profs = [boot_replicates(p, cal["n_boot"], sd) for p, sd in zip(profs, seeds)]
    r = fit_A(loc, profs, I_range=tuple(cal["I_range"]), bc=cal["bc"], A_bounds=tuple(cal["A_bounds"]),
              n_boot=cal["n_boot"], seed=seed, interval_method=method, level=LEVEL)
    lo, hi = r.interval
    df = (min(p["batches"]["s"].shape[0] for p in profs) - 1)
    from scipy.stats import t as student_t

    se = math.log(hi / lo) / 2 / float(student_t.ppf((1 + LEVEL) / 2, df)) if lo > 0 else math.nan
    return {"A": r.A, "interval": [lo, hi], "se_lnA": se, "df": df, "rms_log_I": r.rms_log_I,
            "status": int(r.status)}


def expected_pair_coverage(df, level=LEVEL, n=200000, seed=1):
    """How often another seed's estimate falls inside one seed's interval when both are
    unbiased with the stated error: A_j - A_i has twice the variance of one, and the
    half-width t s_i carries the scatter of s_i (chi-square, df)."""
    from scipy.stats import t as student_t

    rng = np.random.default_rng(seed)
    t = float(student_t.ppf((1 + level) / 2, df))
    s = np.sqrt(rng.chisquare(df, n) / df)
    return float(np.mean(np.abs(rng.standard_normal(n) * math.sqrt(2.0)) < t * s))


def scatter_ratio(groups):
    """How far the estimates of each group (independent samples of one quantity) scatter
    against the errors they state: F = sqrt(pooled variance of ln A about each group's mean /
    mean stated variance), with the 95 % range of the pooled variance (chi-square, nu degrees
    of freedom; the mean stated variance, an average over every estimate, taken as known).
    F = 1 when the errors are right; F = 2 when the intervals are half as wide as they should
    be."""
    from scipy.stats import chi2

    ss, nu, se2 = 0.0, 0, []
    for lnA, se in groups:
        lnA, se = np.asarray(lnA, float), np.asarray(se, float)
        ok = np.isfinite(lnA)                 # every seed's A counts (seed 0's has no such error)
        stated = ok & np.isfinite(se) & (se > 0)
        if ok.sum() < 2 or not stated.any():
            continue
        ss += float(np.sum((lnA[ok] - lnA[ok].mean()) ** 2))
        nu += int(ok.sum()) - 1
        se2 += list(se[stated] ** 2)
    if nu == 0:
        return {"F": math.nan, "range": [math.nan, math.nan], "nu": 0, "sd": math.nan, "se": math.nan}
    var, mse = ss / nu, float(np.mean(se2))
    F = math.sqrt(var / mse)
    return {"F": F, "range": [F * math.sqrt(nu / chi2.ppf(0.975, nu)), F * math.sqrt(nu / chi2.ppf(0.025, nu))],
            "nu": nu, "sd": math.sqrt(var), "se": math.sqrt(mse)}


def planar_seeds(out):
    """The planar law of a second seed against the committed one: each point's mu and I
    against their errors, and the four parameters' moves against their least-squares errors
    (the joint move T = dp (S_0 + S_1)^+ dp, chi-square with 4 degrees of freedom when the
    errors hold)."""
    import warnings

    from scipy.stats import chi2

    from ngf.rheology import LocalRheology

    path = RUNS / "planar.json"
    points = json.loads(path.read_text()) if path.is_file() else []
    rows = []
    for tag in ROWS:
        committed = json.loads((ROOT / "table2" / tag / "result.json").read_text())["result"]
        for seed in sorted({p["seed"] for p in points if p["row"] == tag}):
            mine = sorted([p["point"] for p in points if p["row"] == tag and p["seed"] == seed], key=lambda p: p["V"])
            base = {p["V"]: p for p in committed["planar"]}
            if [p["V"] for p in mine] != sorted(base):
                continue                        # a seed whose row is not complete
            z_mu = [(p["mu"] - base[p["V"]]["mu"]) / math.hypot(p["mu_err"], base[p["V"]]["mu_err"]) for p in mine]
            z_I = [(math.log(p["I"]) - math.log(base[p["V"]]["I"]))
                   / math.hypot(p["I_err"] / p["I"], base[p["V"]]["I_err"] / base[p["V"]]["I"]) for p in mine]

            def law(pts):
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    return LocalRheology.fit(np.array([p["I"] for p in pts]), np.array([p["mu"] for p in pts]),
                                             sigma=np.array([p["mu_err"] for p in pts]))

            a, b = law(list(base.values())), law(mine)
            pooled = law(list(base.values()) + mine)
            keys = ("mu_s", "mu0", "b", "C")
            dp = np.array([getattr(b, k) - getattr(a, k) for k in keys])
            T = float(dp @ np.linalg.pinv(a.cov + b.cov) @ dp)
            A = {name: committed_annuli_A(tag, lw) for name, lw in (("committed_law", a), ("seed_law", b),
                                                                    ("pooled_law", pooled))}
            rows.append({"row": tag, "mu_surf": committed["mu_surf"], "seed": seed, "V": [p["V"] for p in mine],
                         "z_mu": z_mu, "z_lnI": z_I,
                         "chi2_mu": float(np.sum(np.square(z_mu))), "chi2_lnI": float(np.sum(np.square(z_I))),
                         "n": len(mine), "p_mu": float(chi2.sf(np.sum(np.square(z_mu)), len(mine))),
                         "p_lnI": float(chi2.sf(np.sum(np.square(z_I)), len(mine))),
                         "law_0": {k: getattr(a, k) for k in keys}, "law_seed": {k: getattr(b, k) for k in keys},
                         "stderr_0": dict(a.stderr), "stderr_seed": dict(b.stderr),
                         "z_params": [float(d / math.hypot(a.stderr[k], b.stderr[k])) for d, k in zip(dp, keys)],
                         "T": T, "p_T": float(chi2.sf(T, 4)),
                         "scatter_mu": math.sqrt(np.sum(np.square(z_mu)) / len(mine)),
                         "scatter_lnI": math.sqrt(np.sum(np.square(z_I)) / len(mine)),
                         "undetermined_seed": [k for k in keys if not (b.stderr[k] < abs(getattr(b, k)))],
                         "law_pooled": {k: getattr(pooled, k) for k in keys}, "stderr_pooled": dict(pooled.stderr),
                         "A_on_committed_annuli": A,
                         "grain_steps": sum(p["grain_steps"] for p in points if p["row"] == tag and p["seed"] == seed),
                         "wall_time_s": sum(p["wall_time_s"] for p in points if p["row"] == tag and p["seed"] == seed)})
    return rows


def committed_profiles(tag):
    """Table 2's annular profiles of a row, as fit_A takes them (their window means)."""
    doc = json.loads((ROOT / "table2" / tag / "result.json").read_text())
    return [{k: (np.asarray(v, float) if isinstance(v, list) else v) for k, v in p.items()}
            for p in doc["figure_data"]["profiles"]]


def fit_without_interval(law, profiles, cal):
    """A of ``profiles`` with the local law ``law`` and the calibration ``cal``'s settings, no
    interval (an A needs no batches)."""
    from ngf.calibrate import fit_A

    return fit_A(law, profiles, I_range=tuple(cal["I_range"]), bc=cal["bc"], A_bounds=tuple(cal["A_bounds"]),
                 n_boot=0).A


def committed_annuli_A(tag, law):
    """A of Table 2's annuli of a row (their committed profiles, every setting of the row's
    calibration) with the local law ``law`` in place of the row's: what a planar law's change
    does to A, nothing else refitted."""
    return fit_without_interval(law, committed_profiles(tag), _campaign(tag).calibration)


def committed_batches(tag):
    return _campaign(tag).calibration["batches"]


def committed_seed0(tag, loc, cal):
    """Seed 0, the committed run of each annulus (validation/table2): the joint A and its
    interval as Table 2 gives them, and each annulus' A alone refitted from the committed
    profiles (their window means: an A needs no batches)."""
    from scipy.stats import t as student_t

    A = json.loads((ROOT / "table2" / tag / "result.json").read_text())["result"]["A"]
    lo, hi = A["interval"]
    se = math.log(hi / lo) / 2 / float(student_t.ppf((1 + LEVEL) / 2, committed_batches(tag) - 1))
    profiles = committed_profiles(tag)
    alone = {f"{p['R']:g}": fit_without_interval(loc, [p], cal) for p in profiles}
    return {"A": A["A"], "interval": [lo, hi], "se_lnA": se, "alone": alone,
            "A_refitted": fit_without_interval(loc, profiles, cal)}


def cmd_analyse(args):
    from ngf.campaign.analysis import local_law

    index = load_summaries()
    out = {"level": LEVEL, "methods": [m[0] for m in METHODS], "rows": []}
    for tag in ROWS:
        camp = _campaign(tag)
        cal = camp.calibration
        committed = json.loads((ROOT / "table2" / tag / "result.json").read_text())["result"]
        loc = local_law(committed["local"])
        mine = [e for e in index if e["row"] == tag]
        seeds = sorted({e["seed"] for e in mine})
        row = {"row": tag, "mu_surf": committed["mu_surf"], "seeds": seeds,
               "committed": {"A": committed["A"]["A"], "interval": committed["A"]["interval"]},
               "runs": [{k: e[k] for k in ("seed", "R", "steady", "grain_steps", "wall_time_s",
                                           "window_start_travel", "transient_extensions", "data_sha256")}
                        for e in mine], "joint": {}, "alone": {}, "halves": {}}
        seed0 = committed_seed0(tag, loc, cal)
        row["seed0"] = seed0
        for name, method, k in METHODS:
            per_seed = []
            for sd in seeds:
                runs = sorted([e for e in mine if e["seed"] == sd], key=lambda e: e["R"])
                if len(runs) < 3:
                    continue
                per_seed.append({"seed": sd, **fit(loc, [profile(e, k) for e in runs], cal, method, sd)})
            # seed 0, the committed run: its A (the same from every method), and its interval
            # where it is this method's (Table 2's bootstrap)
            own = method == "t" and k == committed_batches(tag)
            per_seed.insert(0, {"seed": 0, "A": seed0["A"], "committed": True,
                                "interval": seed0["interval"] if own else [math.nan, math.nan],
                                "se_lnA": seed0["se_lnA"] if own else math.nan})
            row["joint"][name] = per_seed
            alone = {}
            for R in sorted({e["R"] for e in mine}):
                alone[f"{R:g}"] = ([{"seed": 0, "A": seed0["alone"][f"{R:g}"], "committed": True,
                                     "interval": [math.nan, math.nan], "se_lnA": math.nan}]
                                   + [{"seed": e["seed"], **fit(loc, [profile(e, k)], cal, method, e["seed"])}
                                      for e in sorted(mine, key=lambda e: e["seed"]) if e["R"] == R])
            row["alone"][name] = alone
            if k % 2 == 0 and k // 2 >= 3:        # the window's two halves, each in k/2 batches
                halves = {}
                for e in sorted(mine, key=lambda e: (e["R"], e["seed"])):
                    nb = e["data"]["s"].shape[0]
                    halves[f"R{e['R']:g}_seed{e['seed']}"] = [
                        fit(loc, [profile(e, k // 2, part)], cal, method, e["seed"])
                        for part in (slice(0, nb // 2), slice(nb // 2, nb))]
                row["halves"][name] = halves
            print(f"{tag} {name}: " + ", ".join(f"{p['A']:.3f} [{p['interval'][0]:.3f}, {p['interval'][1]:.3f}]"
                                                 for p in per_seed), flush=True)
        out["rows"].append(row)
    out["coverage"] = coverage(out)
    out["planar"] = planar_seeds(out)
    (HERE / "summary.json").write_text(json.dumps(out, indent=1) + "\n")
    write_md(out)
    plot(out)
    return 0


def plot(out):
    """A per seed with each method's interval (left: the joint fit of both rows), and each
    method's scatter over its stated error with the 95 % range (right)."""
    import matplotlib
    import matplotlib.ticker

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = out["methods"]
    fig, axes = plt.subplots(1, len(out["rows"]) + 1, figsize=(4.2 * (len(out["rows"]) + 1), 3.8))
    for ax, row in zip(axes, out["rows"]):
        for m, name in enumerate(names):
            ps = row["joint"][name]
            x = np.arange(len(ps)) + (m - (len(names) - 1) / 2) * 0.15
            A = np.array([p["A"] for p in ps])
            lo = np.array([p["interval"][0] for p in ps])
            hi = np.array([p["interval"][1] for p in ps])
            ax.errorbar(x, A, yerr=[np.nan_to_num(A - lo), np.nan_to_num(hi - A)], fmt="o", ms=3, capsize=2,
                        label=name)
        seeds = [p["seed"] for p in row["joint"][names[0]]]
        c = row["committed"]
        ax.axhspan(c["interval"][0], c["interval"][1], color="0.85", zorder=0, label="Table 2 (seed 0)")
        ax.axhline(c["A"], color="0.5", lw=0.8, zorder=0)
        ax.set_xticks(range(len(seeds)), [f"seed {s}" + (" (Table 2)" if s == 0 else "") for s in seeds])
        ax.set_yscale("log")
        ax.set_ylabel("A")
        ax.set_title(f"μ_surf = {row['mu_surf']:g}: the three annuli fitted together")
    ax = axes[-1]
    labels = {"joint": "seeds, the three annuli together", "alone": "seeds, each annulus alone",
              "halves": "the two halves of each run's window"}
    for j, which in enumerate(labels):
        for m, name in enumerate(names):
            c = out["coverage"][name].get(which)
            if c is None or not np.isfinite(c["F"]):
                continue
            y = m + (j - 1) * 0.22
            ax.errorbar([c["F"]], [y], xerr=[[c["F"] - c["range"][0]], [c["range"][1] - c["F"]]], fmt="os^"[j],
                        color=f"C{m}", capsize=2, label=labels[which] if m == 0 else None)
    ax.axvline(1.0, color="k", lw=0.8)
    ax.set_yticks(range(len(names)), [n.replace(", ", "\n") for n in names], fontsize=7)
    ax.set_xscale("log")
    ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    ax.set_xticks([0.3, 0.5, 1, 2, 3], ["0.3", "0.5", "1", "2", "3"])
    ax.set_xlabel("scatter of ln A / its stated error (F)")
    ax.legend(fontsize=7)
    axes[0].legend(fontsize=6, loc="best")
    fig.tight_layout()
    fig.savefig(HERE / "coverage.png", dpi=110)
    plt.close(fig)


def _groups(out, name, which):
    if which == "joint":
        return [([math.log(p["A"]) for p in row["joint"][name]], [p["se_lnA"] for p in row["joint"][name]])
                for row in out["rows"]]
    return [([math.log(p["A"]) for p in ps], [p["se_lnA"] for p in ps])
            for row in out["rows"] for ps in row["alone"][name].values()]


def _pairs(ps):
    hit = n = 0
    for p in ps:
        if not np.isfinite(p["interval"][0]):
            continue                          # no interval of this method (seed 0)
        for q in ps:
            if q is p:
                continue
            n += 1
            hit += p["interval"][0] <= q["A"] <= p["interval"][1]
    return hit, n


def coverage(out):
    res = {}
    for name, method, k in METHODS:
        entry = {}
        for which in ("joint", "alone"):
            sets = ([row["joint"][name] for row in out["rows"]] if which == "joint"
                    else [ps for row in out["rows"] for ps in row["alone"][name].values()])
            hit = n = 0
            for ps in sets:
                h, m = _pairs(ps)
                hit, n = hit + h, n + m
            df = k - 1
            entry[which] = {"pairs": n, "inside": hit, "fraction": hit / n if n else math.nan,
                            "expected": expected_pair_coverage(df), **scatter_ratio(_groups(out, name, which))}
        if k % 2 == 0 and k // 2 >= 3:
            sets = [ps for row in out["rows"] for ps in row["halves"][name].values()]
            hit = n = 0
            for ps in sets:
                h, m = _pairs(ps)
                hit, n = hit + h, n + m
            entry["halves"] = {"pairs": n, "inside": hit, "fraction": hit / n if n else math.nan,
                               "expected": expected_pair_coverage(k // 2 - 1),
                               **scatter_ratio([([math.log(p["A"]) for p in ps], [p["se_lnA"] for p in ps])
                                                for ps in sets])}
        res[name] = entry
    return res


def _fmt(p):
    lo, hi = p["interval"]
    return f"{p['A']:.3f}" + (f" [{lo:.3f}, {hi:.3f}]" if np.isfinite(lo) else "")


def write_md(out):
    names = out["methods"]
    lines = ["# A's interval against independent seeds (generated by `validation/intervals.py analyse`)", "",
             f"Level {out['level']:.0%}. Seed 0 is the committed run of Table 2 (its interval is Table 2's, "
             "made by the bootstrap over 6 batches); seeds 1–3 start from other loose packings, same protocol.", ""]
    for row in out["rows"]:
        lines += [f"## μ_surf = {row['mu_surf']:g}: the three annuli fitted together", "",
                  "| method | " + " | ".join(f"seed {p['seed']}" for p in row["joint"][names[0]]) + " |",
                  "|---|" + "---|" * len(row["joint"][names[0]])]
        for name in names:
            lines.append(f"| {name} | " + " | ".join(_fmt(p) for p in row["joint"][name]) + " |")
        lines += ["", f"Each annulus alone ({names[1]}):", "",
                  "| R | " + " | ".join(f"seed {p['seed']}" for p in next(iter(row["alone"][names[1]].values()))) + " |",
                  "|---|" + "---|" * len(next(iter(row["alone"][names[1]].values())))]
        for R, ps in row["alone"][names[1]].items():
            lines.append(f"| {R} | " + " | ".join(_fmt(p) for p in ps) + " |")
        lines.append("")
    lines += ["## Coverage", "",
              "F: the scatter of ln A between independent estimates over the error they state (1 when the "
              "intervals are right, 2 when they are half as wide as they should be), with its 95 % range; "
              "inside: how often another seed's A (or the other half's) falls in an interval, against what "
              "right intervals give (the difference of two estimates has twice the variance of one).", "",
              "| method | seeds, joint fits: F (ν) | inside | seeds, single annuli: F (ν) | inside | "
              "halves of a window: F (ν) | inside |", "|---|---|---|---|---|---|---|"]
    for name, e in out["coverage"].items():
        cells = []
        for which in ("joint", "alone", "halves"):
            c = e.get(which)
            if c is None or not np.isfinite(c["F"]):
                cells += ["–", "–"]
                continue
            cells += [f"{c['F']:.2f} [{c['range'][0]:.2f}, {c['range'][1]:.2f}] ({c['nu']})",
                      f"{c['inside']}/{c['pairs']} ({c['expected']:.0%} expected)"]
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    if out.get("planar"):
        lines += ["", "## The planar law: a second seed", "",
                  "Each point of the second seed against the committed one (z: the difference over the two "
                  "errors combined); the scatter factor is √(χ²/n), 1 where the points' errors hold. The law "
                  "of the seed's points alone, and of both seeds' points pooled, against the committed law "
                  "(μ_s, μ_0, b, C ± least-squares error); A refitted on Table 2's annuli of the row with each "
                  "law, nothing else refitted (their profiles and every setting of the row's calibration).", "",
                  "| μ_surf | seed | χ² of μ per point (n, p) | χ² of ln I per point (p) | scatter factor μ, ln I | "
                  "z of μ_s, μ_0, b, C | T (p) | not determined by the seed's points | committed law | "
                  "pooled law | A: committed law, seed's, pooled | grain-steps | time |",
                  "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]

        def law(v, e):
            return ", ".join(f"{v[k]:.3g} ± {e[k]:.2g}" for k in ("mu_s", "mu0", "b", "C"))

        for r in out["planar"]:
            A = r.get("A_on_committed_annuli", {})
            lines.append(f"| {r['mu_surf']:g} | {r['seed']} | {r['chi2_mu']:.1f} ({r['n']}, {r['p_mu']:.2g}) | "
                         f"{r['chi2_lnI']:.1f} ({r['p_lnI']:.2g}) | {r['scatter_mu']:.2f}, {r['scatter_lnI']:.2f} | "
                         + ", ".join(f"{z:+.1f}" for z in r["z_params"])
                         + f" | {r['T']:.1f} ({r['p_T']:.2g}) | {', '.join(r['undetermined_seed']) or 'none'} | "
                         f"{law(r['law_0'], r['stderr_0'])} | {law(r['law_pooled'], r['stderr_pooled'])} | "
                         + ", ".join(f"{A[k]:.3f}" for k in ("committed_law", "seed_law", "pooled_law"))
                         + f" | {r['grain_steps']:.3g} | {r['wall_time_s']:.0f} s |")
    runs = [r for row in out["rows"] for r in row["runs"]]
    lines += ["", f"Annular runs: {len(runs)}, {sum(r['grain_steps'] for r in runs):.3g} grain-steps, "
              f"{sum(r['wall_time_s'] for r in runs):.0f} s of run time; every window steady by its test: "
              f"{all(r['steady'] for r in runs)}."]
    (HERE / "summary.md").write_text("\n".join(lines) + "\n")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    p = sub.add_parser("run")
    p.add_argument("--out", required=True)
    p.add_argument("--seeds", type=int, nargs="*", default=[0, 1, 2, 3])
    p.add_argument("--planar-seeds", type=int, nargs="*", default=[1])
    p.add_argument("--rows", nargs="*", choices=ROWS, help="only these rows (default: both)")
    p.add_argument("--R", type=float, nargs="*", help="only the annuli of these R (default: all three)")
    p.add_argument("--workers", type=int, default=None)
    p.set_defaults(func=cmd_run)
    p = sub.add_parser("summarise")
    p.add_argument("--runs", required=True)
    p.add_argument("--seeds", type=int, nargs="*", default=[0, 1, 2, 3])
    p.add_argument("--planar-seeds", type=int, nargs="*", default=[1])
    p.set_defaults(func=cmd_summarise)
    p = sub.add_parser("analyse")
    p.set_defaults(func=cmd_analyse)
    args = ap.parse_args(argv)
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())

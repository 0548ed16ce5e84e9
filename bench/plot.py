#!/usr/bin/env python3
"""Charts and tables from `volflow bench` results (see bench/README.md).

  python3 bench/plot.py RESULTS_DIR           charts (PNG + SVG) and Markdown in RESULTS_DIR/charts
  python3 bench/plot.py check RESULTS_DIR     validate results.jsonl and results.csv (CI smoke test)
  python3 bench/plot.py cachegrind --volflow BUILD/apps/volflow -o OUT_DIR [options]
                                              simulated cache behaviour against tiling (paper Fig. 3)

Each chart is drawn only when the results hold what it needs; the script says what it made.
"""

import argparse
import csv
import json
import math
import os
import re
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import simulate_scheduling  # noqa: E402

# The paper's Table 1 (parallel-zsweep.txt, "Rendering times on frodo", a 16-processor SGI
# Origin 3000 with 400 MHz R12000s): seconds per frame by image size, processors and dataset.
# SPXk is SPX with every tet split into 8, k times (SPX1 = SPX x8 ... SPX3 = SPX x512).
PAPER_TABLE1 = {
    512: {1: [4.51, 9.95, 38.10, 186.05], 2: [2.32, 5.09, 19.65, 97.96],
          4: [1.18, 2.62, 10.37, 50.55], 8: [0.63, 1.39, 5.60, 26.63],
          16: [1.38, 1.93, 10.30, 27.56]},
    1024: {1: [15.39, 27.86, 73.40, 267.46], 2: [7.78, 13.97, 36.85, 135.13],
           4: [3.99, 7.08, 18.47, 68.12], 8: [2.11, 3.71, 9.71, 36.27],
           16: [1.28, 2.17, 5.61, 21.72]},
    2048: {1: [82.89, 145.74, 298.78, 731.99], 2: [41.85, 73.08, 150.23, 375.3],
           4: [21.17, 36.71, 75.65, 188.3], 8: [11.04, 19.07, 39.20, 98.09],
           16: [6.50, 10.96, 22.07, 56.27]},
}
PAPER_TETS = [12936, 103488, 827904, 6623232]  # SPX has 12,936 tets; each level multiplies by 8
TABLE1_COLUMNS = ["SPX", "SPX\u00d78", "SPX\u00d764", "SPX\u00d7512"]

ERROR_FLOOR = 1e-9  # exact results (error 0) are drawn here on the log axis


def load_ok(results_dir):
    records = simulate_scheduling.load_records(results_dir)
    return records, [r for r in records if r.get("status") == "ok"]


def params(r):
    return r.get("params", {})


def size_label(r):
    return "%dx%d" % (r.get("width", 0), r.get("height", 0))


def tile_count(r):
    p = params(r)
    ts = p.get("tile_size", 0) or 0
    if ts > 0:
        return math.ceil(r["width"] / ts) * math.ceil(r["height"] / ts)
    m = re.fullmatch(r"(\d+)x(\d+)", str(p.get("tiles", "")))
    return int(m.group(1)) * int(m.group(2)) if m else None


def tiles_label(r):
    p = params(r)
    ts = p.get("tile_size", 0) or 0
    return ("%dpx" % ts) if ts > 0 else str(p.get("tiles", "?"))


def frame_median(r):
    return r.get("frame_seconds", {}).get("median")


def threads_of(r):
    return r.get("threads_effective", r.get("threads", 1))


def fmt_seconds(s):
    if s is None:
        return "\u2013"
    if s >= 100:
        return "%.0f" % s
    if s >= 10:
        return "%.1f" % s
    if s >= 0.1:
        return "%.2f" % s
    return "%.3g" % s


def machine_line(records):
    for r in records:
        m = r.get("machine")
        if m:
            commit = (m.get("git_commit") or "")[:10] or "unknown"
            dirty = " (dirty)" if m.get("git_dirty") else ""
            return "%s, %s logical cores (%s physical), %.1f GiB, %s, %s build, TBB %s, commit %s%s" % (
                m.get("cpu"), m.get("logical_cores"), m.get("physical_cores"),
                (m.get("memory_bytes") or 0) / 2**30, m.get("compiler"), m.get("build_type"),
                m.get("tbb"), commit, dirty)
    return "unknown machine"


def pyplot():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def save(fig, out_dir, name, made):
    os.makedirs(out_dir, exist_ok=True)
    for ext in ("png", "svg"):
        fig.savefig(os.path.join(out_dir, "%s.%s" % (name, ext)), dpi=130, bbox_inches="tight")
    made.append(name)


def grid_of(plt, n, width=5.0, height=4.0):
    cols = min(3, n)
    rows = math.ceil(n / cols)
    # Constrained layout keeps panel titles, axis labels and the suptitle apart.
    fig, axes = plt.subplots(rows, cols, figsize=(width * cols, height * rows), squeeze=False,
                             layout="constrained")
    flat = [a for row in axes for a in row]
    for a in flat[n:]:
        a.set_visible(False)
    return fig, flat[:n]


def palette(plt, keys):
    """One colour per series name, the same in every panel of a figure."""
    keys = sorted(set(keys))
    cmap = plt.get_cmap("tab10" if len(keys) <= 10 else "tab20")
    return {k: cmap(i % cmap.N) for i, k in enumerate(keys)}


def legend_beside(fig, axes):
    """One legend for the whole figure, right of the panels, so that it covers no data."""
    handles, labels = {}, []
    for ax in axes:
        for h, l in zip(*ax.get_legend_handles_labels()):
            if l not in handles:
                handles[l] = h
                labels.append(l)
    if labels:
        fig.legend([handles[l] for l in labels], labels, loc="center left",
                   bbox_to_anchor=(1.0, 0.5), fontsize=8, frameon=False)


def pareto(points):
    """Points (time, error) not beaten by a point that is both faster and at least as exact."""
    front = []
    best = math.inf
    for t, e in sorted(points):
        if e < best:
            front.append((t, e))
            best = e
    return front


def chart_error_vs_time(plt, ok, out_dir, made, metric, name, ylabel):
    rows = [r for r in ok if r.get("accuracy") and frame_median(r)]
    if not rows:
        return "error vs time (%s): no run has an accuracy result" % metric
    panels = {}
    for r in rows:
        panels.setdefault((r.get("scene_label", r.get("scene")), size_label(r)), []).append(r)
    def series_key(r):
        method = params(r).get("method")
        # Bricks sample volumes (no integrator choice); the reference is always exact.
        return method if method in ("bricks", "reference") else "%s \u00d7 %s" % (
            method, params(r).get("integrator"))

    colours = palette(plt, [series_key(r) for r in rows])
    fig, axes = grid_of(plt, len(panels))
    for ax, ((scene, size), rs) in zip(axes, sorted(panels.items())):
        series = {}
        for r in rs:
            err = r["accuracy"].get(metric) or 0.0
            series.setdefault(series_key(r), []).append(
                (frame_median(r), max(err, ERROR_FLOOR), err == 0.0))
        for key, pts in sorted(series.items()):
            pts.sort()
            style = "s:" if key.startswith("vtk-") else "o-"  # peers dotted, square markers
            line, = ax.plot([p[0] for p in pts], [p[1] for p in pts], style, label=key, alpha=0.85,
                            color=colours[key])
            exact = [p for p in pts if p[2]]
            if exact:
                ax.plot([p[0] for p in exact], [p[1] for p in exact], "o", mfc="none", ms=11,
                        color=line.get_color())
        front = pareto([(p[0], p[1]) for pts in series.values() for p in pts])
        if front:
            xs, ys = [], []
            for i, (t, e) in enumerate(front):
                xs += [t] if i == 0 else [t, t]
                ys += [e] if i == 0 else [front[i - 1][1], e]
            ax.plot(xs, ys, "k--", lw=1, label="Pareto front")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("frame time [s] (median)")
        ax.set_ylabel(ylabel)
        ax.set_title("%s %s" % (scene, size), fontsize=10)
        ax.grid(True, which="both", alpha=0.3)
    legend_beside(fig, axes)
    fig.suptitle("Error against time (ringed: exact, drawn at %g)" % ERROR_FLOOR, fontsize=11)
    save(fig, out_dir, name, made)
    plt.close(fig)
    return None


def chart_cost_vs_size(plt, ok, out_dir, made):
    """Core time per segment (frame median x threads granted / segments) and frame time against
    the mesh's tets, one panel pair per image size; the peers (which count no segments) appear in
    the frame-time panels, dotted."""
    rows = [r for r in ok if frame_median(r) and (r.get("scene_info") or {}).get("tets")
            and params(r).get("method") != "reference"]
    tets = {r["scene_info"]["tets"] for r in rows}
    if len(tets) < 2:
        return "cost vs size: no method was run on two or more mesh sizes"
    def series_key(r):
        method = params(r).get("method")
        what = method if method.startswith("vtk-") else "%s \u00d7 %s" % (
            method, params(r).get("integrator"))
        return "%s, %s thr" % (what, threads_of(r))
    colours = palette(plt, [series_key(r) for r in rows])
    sizes = sorted({size_label(r) for r in rows}, key=lambda s: [int(v) for v in s.split("x")])
    fig, axes = grid_of(plt, 2 * len(sizes))
    for i, size in enumerate(sizes):
        ax_ns, ax_t = axes[2 * i], axes[2 * i + 1]
        per_ns, per_t = {}, {}
        for r in rows:
            if size_label(r) != size:
                continue
            n = r["scene_info"]["tets"]
            per_t.setdefault(series_key(r), {})[n] = frame_median(r)
            segments = (r.get("counts") or {}).get("segments")
            if segments:
                per_ns.setdefault(series_key(r), {})[n] = (
                    frame_median(r) * threads_of(r) / segments * 1e9)
        for ax, series in ((ax_ns, per_ns), (ax_t, per_t)):
            for key, pts in sorted(series.items()):
                xs = sorted(pts)
                ax.plot(xs, [pts[x] for x in xs], "s:" if key.startswith("vtk-") else "o-",
                        label=key, color=colours[key], alpha=0.85)
            ax.set_xscale("log")
            ax.set_xlabel("tets")
            ax.grid(True, which="both", alpha=0.3)
        ax_ns.set_ylabel("core ns per segment")
        ax_ns.set_title("%s: core time per segment" % size, fontsize=10)
        ax_t.set_yscale("log")
        ax_t.set_ylabel("frame time [s] (median)")
        ax_t.set_title("%s: frame time" % size, fontsize=10)
    legend_beside(fig, axes)
    fig.suptitle("Cost against mesh size (threads granted x frame time / segments)", fontsize=11)
    save(fig, out_dir, "cost_vs_size", made)
    plt.close(fig)
    return None


def chart_scaling(plt, ok, out_dir, made):
    groups = {}
    for r in ok:
        p = dict(params(r))
        p.pop("threads", None)
        key = (r.get("scene_label", r.get("scene")), size_label(r), json.dumps(p, sort_keys=True))
        groups.setdefault(key, {})
        t = threads_of(r)
        if frame_median(r) and (t not in groups[key] or frame_median(r) < groups[key][t]):
            groups[key][t] = frame_median(r)
    groups = {k: v for k, v in groups.items() if len(v) >= 2}
    if not groups:
        return "scaling: no configuration was run with two or more thread counts"
    fig, (ax_t, ax_e) = plt.subplots(1, 2, figsize=(11, 4.2), layout="constrained")
    for (scene, size, p), times in sorted(groups.items()):
        p = json.loads(p)
        label = "%s %s %s/%s %s %s" % (scene, size, p.get("method"), p.get("integrator"),
                                       p.get("index"), p.get("tiles"))
        ts = sorted(times)
        t0 = ts[0]
        ax_t.plot(ts, [times[t] for t in ts], "o-", label=label)
        ax_e.plot(ts, [times[t0] * t0 / (times[t] * t) for t in ts], "o-", label=label)
    ticks = sorted({t for times in groups.values() for t in times})
    for ax in (ax_t, ax_e):
        ax.set_xscale("log", base=2)
        ax.set_xticks(ticks)
        ax.set_xticklabels([str(t) for t in ticks])
        ax.minorticks_off()
    ax_t.set_yscale("log")
    ax_t.set_xlabel("threads")
    ax_t.set_ylabel("frame time [s]")
    ax_e.axhline(1.0, color="k", lw=0.8, ls=":")
    ax_e.set_ylim(0, 1.1)
    ax_e.set_xlabel("threads")
    ax_e.set_ylabel("parallel efficiency T(1) / (p T(p))")
    for ax in (ax_t, ax_e):
        ax.grid(True, which="both", alpha=0.3)
    legend_beside(fig, [ax_t])
    fig.suptitle("Scaling (threads actually granted)", fontsize=11)
    save(fig, out_dir, "scaling", made)
    plt.close(fig)
    return None


def chart_imbalance(plt, ok, out_dir, made):
    rows = [r for r in ok if threads_of(r) >= 2 and tile_count(r) and r.get("load_imbalance")]
    groups = {}
    for r in rows:
        key = (r.get("scene_label", r.get("scene")), size_label(r), params(r).get("method"),
               threads_of(r))
        groups.setdefault(key, {})[tile_count(r)] = (tiles_label(r), r["load_imbalance"]["median"])
    groups = {k: v for k, v in groups.items() if len(v) >= 2}
    if not groups:
        return "load imbalance: needs runs on >= 2 threads at two or more tile grids"
    fig, ax = plt.subplots(figsize=(6.5, 4.2), layout="constrained")
    labels = {}
    for (scene, size, method, threads), pts in sorted(groups.items()):
        xs = sorted(pts)
        ax.plot(xs, [100 * pts[x][1] for x in xs], "o-",
                label="%s %s %s, %d threads" % (scene, size, method, threads))
        labels.update({x: pts[x][0] for x in xs})
    ax.set_xscale("log", base=2)
    ax.set_xticks(sorted(labels))
    ax.set_xticklabels([labels[x] for x in sorted(labels)], rotation=30)
    ax.set_xlabel("tile grid")
    ax.set_ylabel("load imbalance 1 - t_avg / t_max [%]")
    ax.grid(True, alpha=0.3)
    legend_beside(fig, [ax])
    ax.set_title("Load imbalance against tiling (paper Fig. 5: < 5% at 16x16)", fontsize=10)
    save(fig, out_dir, "load_imbalance", made)
    plt.close(fig)
    return None


def chart_indexes(plt, ok, out_dir, made):
    rows = [r for r in ok if params(r).get("index") and tile_count(r)
            and params(r).get("method") == "zsweep"]
    series_by_scene = {}
    for r in rows:
        key = (r.get("scene_label", r.get("scene")), size_label(r))
        series_by_scene.setdefault(key, {}).setdefault(params(r)["index"], []).append(r)
    series_by_scene = {k: v for k, v in series_by_scene.items() if len(v) >= 2}
    if not series_by_scene:
        return "index comparison: needs zsweep runs with two or more indexes on one scene"
    scenes = sorted(series_by_scene)
    fig, axes = plt.subplots(len(scenes), 3, figsize=(14, 3.6 * len(scenes)), squeeze=False,
                             layout="constrained")
    for row, key in zip(axes, scenes):
        for s, rs in sorted(series_by_scene.get(key, {}).items()):
            rs = sorted(rs, key=tile_count)
            xs = [tile_count(r) for r in rs]
            query = [sum(v.get("median", 0) for k, v in r.get("phase_seconds", {}).items()
                         if "query" in k) for r in rs]
            row[0].plot(xs, [r.get("setup_seconds", 0) for r in rs], "o-", label=s)
            row[1].plot(xs, query, "o-", label=s)
            row[2].plot(xs, [frame_median(r) for r in rs], "o-", label=s)
        for ax, title in zip(row, ("build (setup) [s]", "query phase [s, summed over threads]",
                                   "frame [s]")):
            ax.set_xscale("log", base=2)
            ax.set_yscale("log")
            ax.set_xlabel("tiles")
            ax.set_title("%s %s: %s" % (key[0], key[1], title), fontsize=9)
            ax.grid(True, which="both", alpha=0.3)
    legend_beside(fig, [a for row in axes for a in row])
    save(fig, out_dir, "indexes", made)
    plt.close(fig)
    return None


def chart_scheduling(plt, records, out_dir, made):
    rows = simulate_scheduling.simulate(records)
    if not rows:
        return "scheduling simulation: no run recorded per-tile costs (work_item_seconds)"
    simulate_scheduling.write_csv(rows, os.path.join(out_dir, "scheduling.csv"))
    runs = {}
    for row in rows:
        runs.setdefault(row["run"], []).append(row)
    fig, ax = plt.subplots(figsize=(7, 4.4), layout="constrained")
    for run, rs in sorted(runs.items()):
        ps = [r["workers"] for r in rs]
        line, = ax.plot(ps, [100 * r["efficiency_tile_order"] for r in rs], "-",
                        label="%s (%d tiles, tile order)" % (run, rs[0]["tiles"]))
        ax.plot(ps, [100 * r["efficiency_largest_first"] for r in rs], ":", color=line.get_color())
    lo, hi = simulate_scheduling.PAPER_EFFICIENCY_AT_16
    ax.errorbar([16], [100 * (lo + hi) / 2], yerr=[[100 * (hi - lo) / 2]], fmt="k*", ms=10,
                capsize=4, label="paper, measured at 16 processors")
    ax.set_xscale("log", base=2)
    ax.set_xticks([1, 2, 4, 8, 16, 32, 64])
    ax.set_xticklabels(["1", "2", "4", "8", "16", "32", "64"])
    ax.set_ylim(0, 105)
    ax.set_xlabel("simulated workers P")
    ax.set_ylabel("predicted efficiency of the tile phase [%]")
    ax.grid(True, which="both", alpha=0.3)
    legend_beside(fig, [ax])
    ax.set_title("Dynamic tile scheduling simulated from measured tile costs\n"
                 "(solid: tiles in order, as the work queue; dotted: largest first)", fontsize=9)
    save(fig, out_dir, "scheduling", made)
    plt.close(fig)
    return None


def table1(ok, records):
    cells = {}  # (size, threads, level) -> seconds
    source = set()
    for r in ok:
        d = r.get("scene_def", {})
        if d.get("generator") not in ("spx", "spx-file"):
            continue
        p = params(r)
        if (p.get("method") != "zsweep" or p.get("integrator") != "exact"
                or r.get("width") != r.get("height")):
            continue
        key = (r["width"], threads_of(r), int(d.get("subdivide", 0)))
        if key not in cells or frame_median(r) < cells[key][0]:
            cells[key] = (frame_median(r), r.get("scene_info", {}).get("tets"))
            source.add(r.get("scene_info", {}).get("source", "?"))
    if not cells:
        return None
    lines = ["# Table 1 of the paper, redone", "",
             "Seconds per frame, ZSWEEP (`--method zsweep --integrator exact`), best over the "
             "tilings and indexes run; **ours** on %s; *paper* on frodo (16-processor SGI Origin 3000, "
             "400 MHz R12000; parallel-zsweep.txt, Table 1). The paper rendered each dataset "
             "ten times along a rotation about y and reports seconds per image." % machine_line(records),
             "", "Mesh: " + "; ".join(sorted(source)), ""]
    sizes = sorted({k[0] for k in cells} | set(PAPER_TABLE1))
    for size in sizes:
        ours_threads = sorted({k[1] for k in cells if k[0] == size})
        rows = sorted(set(ours_threads) | set(PAPER_TABLE1.get(size, {})))
        lines.append("## %d\u00d7%d" % (size, size))
        lines.append("")
        head = "| threads | " + " | ".join("%s ours | %s paper" % (c, c) for c in TABLE1_COLUMNS) + " |"
        lines.append(head)
        lines.append("|" + "---|" * (1 + 2 * len(TABLE1_COLUMNS)))
        for t in rows:
            cols = []
            for level in range(4):
                ours = cells.get((size, t, level))
                paper = PAPER_TABLE1.get(size, {}).get(t)
                cols.append("**%s**" % fmt_seconds(ours[0]) if ours else "\u2013")
                cols.append("*%s*" % fmt_seconds(paper[level]) if paper else "\u2013")
            lines.append("| %d | %s |" % (t, " | ".join(cols)))
        rates = []
        for level in range(4):
            best = [v for k, v in cells.items() if k[0] == size and k[2] == level]
            if best:
                seconds, tets = min(best, key=lambda v: v[0])
                rates.append("%s: %.0fK tets/s" % (TABLE1_COLUMNS[level],
                                                   (tets or PAPER_TETS[level]) / seconds / 1e3))
        if rates:
            lines.append("")
            lines.append("Best rate here: " + ", ".join(rates) + ".")
        lines.append("")
    return "\n".join(lines) + "\n"


def peers_table(ok):
    """Each VTK peer beside the fastest of our runs on the same scene and size whose error is equal
    or lower (the claim is: faster at equal or lower error)."""
    peers = [r for r in ok if str(params(r).get("method", "")).startswith("vtk-") and r.get("accuracy")]
    if not peers:
        return None
    ours = [r for r in ok if not str(params(r).get("method", "")).startswith("vtk-")
            and r.get("accuracy") and frame_median(r) and params(r).get("method") != "reference"]
    lines = ["# VTK peers", "",
             "Same scene, camera, transfer function and image; time of the render only (median); "
             "error against our exact reference (RMSE / max abs over premultiplied RGBA; VTK's "
             "frame buffer has 8 bits per channel, so its floor is about 2e-3 max abs). "
             "*Ours* is our fastest run on the same scene and size with RMSE ≤ the peer's; "
             "speed-up is the peer's time over ours. Threads are those granted; VTK's ZSWEEP uses one "
             "whatever the setting, and projected tetrahedra draw through OpenGL (here Mesa "
             "llvmpipe under Xvfb, with its own threads).", "",
             "| scene | size | peer | integrator / step | threads | peer s | peer RMSE | peer max abs "
             "| ours | ours s | ours RMSE | speed-up |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in sorted(peers, key=lambda r: (r.get("scene", ""), size_label(r), params(r).get("method"))):
        a = r["accuracy"]
        same = [o for o in ours if o.get("scene") == r.get("scene") and size_label(o) == size_label(r)
                and o["accuracy"]["rmse"] <= a["rmse"]]
        best = min(same, key=frame_median) if same else None
        if best:
            bp = params(best)
            what = "%s/%s %s thr" % (bp.get("method"), bp.get("integrator") if bp.get("method") != "bricks"
                                      else "step %g" % bp.get("step", 0), threads_of(best))
            tail = "%s | %s | %.3g | %.1f×" % (what, fmt_seconds(frame_median(best)),
                                                   best["accuracy"]["rmse"],
                                                   frame_median(r) / frame_median(best))
        else:
            tail = "none at this error | | |"
        # The fixed-point mapper has no integrator choice; its sample distance is the step.
        how = ("step %g" % params(r).get("step", 0) if params(r).get("method") == "vtk-fixed-point"
               else params(r).get("integrator"))
        lines.append("| %s | %s | %s | %s | %s | %s | %.3g | %.3g | %s |" % (
            r.get("scene_label", r.get("scene")), size_label(r), params(r).get("method"),
            how, threads_of(r), fmt_seconds(frame_median(r)), a["rmse"],
            a["max_abs"], tail))
    return "\n".join(lines) + "\n"


def summary(records):
    lines = ["# Bench results", "", "Machine: " + machine_line(records), "",
             "| scene | size | method | integrator | index | tiles | threads | frame s (median) "
             "| setup s | Mtets/s | RMSE | max abs | status |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in records:
        p = r.get("params", r.get("settings", {}))
        a = r.get("accuracy") or {}
        tps = r.get("tets_per_second")
        status = r.get("status")
        if status != "ok":
            status = "%s: %s" % (status, (r.get("error") or "")[:80].replace("|", "/"))
        lines.append("| %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s |" % (
            r.get("scene"), size_label(r), p.get("method", ""), p.get("integrator", ""),
            p.get("index", ""), p.get("tiles", ""), threads_of(r), fmt_seconds(frame_median(r)),
            fmt_seconds(r.get("setup_seconds")), "%.2f" % (tps / 1e6) if tps else "",
            "%.3g" % a["rmse"] if "rmse" in a else "", "%.3g" % a["max_abs"] if "max_abs" in a else "",
            status))
    return "\n".join(lines) + "\n"


def make_charts(results_dir):
    records, ok = load_ok(results_dir)
    out_dir = os.path.join(results_dir, "charts")
    os.makedirs(out_dir, exist_ok=True)
    made, skipped = [], []
    with open(os.path.join(out_dir, "summary.md"), "w", encoding="utf-8") as f:
        f.write(summary(records))
    made.append("summary.md")
    t1 = table1(ok, records)
    if t1:
        with open(os.path.join(out_dir, "table1.md"), "w", encoding="utf-8") as f:
            f.write(t1)
        made.append("table1.md")
    else:
        skipped.append("table 1: no zsweep run on an SPX scene")
    pt = peers_table(ok)
    if pt:
        with open(os.path.join(out_dir, "peers.md"), "w", encoding="utf-8") as f:
            f.write(pt)
        made.append("peers.md")
    plt = pyplot()
    for why in (
            chart_error_vs_time(plt, ok, out_dir, made, "rmse", "error_vs_time", "RMSE (premultiplied RGBA)"),
            chart_error_vs_time(plt, ok, out_dir, made, "max_abs", "error_vs_time_maxabs",
                                "max abs error"),
            chart_scaling(plt, ok, out_dir, made),
            chart_cost_vs_size(plt, ok, out_dir, made),
            chart_imbalance(plt, ok, out_dir, made),
            chart_indexes(plt, ok, out_dir, made),
            chart_scheduling(plt, records, out_dir, made)):
        if why:
            skipped.append(why)
    print("plot: %d records (%d ok) -> %s: %s" % (len(records), len(ok), out_dir, ", ".join(made)))
    for why in skipped:
        print("plot: skipped %s" % why)
    return 0


def check(results_dir):
    """Strict: every line parses, every record has its core fields, the CSV matches."""
    problems = []
    path = os.path.join(results_dir, "results.jsonl")
    latest = {}
    with open(path, encoding="utf-8") as f:
        for n, line in enumerate(f, 1):
            if not line.strip():
                continue
            try:
                r = json.loads(line)
            except json.JSONDecodeError as e:
                problems.append("%s:%d: %s" % (path, n, e))
                continue
            for key in ("point", "status", "scene", "machine", "width", "height", "threads"):
                if key not in r:
                    problems.append("%s:%d: no '%s'" % (path, n, key))
            if r.get("status") == "ok":
                for key in ("frame_seconds", "setup_seconds", "params", "memory"):
                    if key not in r:
                        problems.append("%s:%d: ok record without '%s'" % (path, n, key))
            elif not r.get("error"):
                problems.append("%s:%d: %s record without an error" % (path, n, r.get("status")))
            latest[r.get("point")] = r
    csv_path = os.path.join(results_dir, "results.csv")
    with open(csv_path, newline="", encoding="utf-8") as f:
        rows = list(csv.reader(f))
    if not rows or rows[0][:2] != ["point", "status"]:
        problems.append("%s: no header" % csv_path)
    else:
        ids = [row[0] for row in rows[1:]]
        if sorted(ids) != sorted(latest):
            problems.append("%s: %d rows for %d points" % (csv_path, len(ids), len(latest)))
        if any(len(row) != len(rows[0]) for row in rows[1:]):
            problems.append("%s: rows of different lengths" % csv_path)
    counts = {}
    for r in latest.values():
        counts[r.get("status")] = counts.get(r.get("status"), 0) + 1
    for p in problems:
        print("check: " + p)
    print("check: %d points (%s); %s" % (
        len(latest), ", ".join("%d %s" % (v, k) for k, v in sorted(counts.items())),
        "OK" if not problems else "%d problems" % len(problems)))
    return 1 if problems else 0


def parse_cachegrind(path):
    """Totals from a cachegrind/callgrind output file: {event: count}."""
    events, totals = None, None
    with open(path, encoding="utf-8", errors="replace") as f:
        for line in f:
            if line.startswith("events:"):
                events = line.split()[1:]
            elif line.startswith("summary:") or line.startswith("totals:"):
                totals = [int(x) for x in line.split()[1:]]
    if not events or totals is None:
        raise RuntimeError("%s: no events/summary lines" % path)
    return dict(zip(events, totals + [0] * (len(events) - len(totals))))


DEFAULT_CACHE = "--I1=32768,8,64 --D1=32768,8,64 --LL=1048576,16,64"

# Valgrind 3.19 cannot decode RDTSCP on CPUs whose CPUID does not list it (common in VMs), and
# libhwy, loaded by OpenImageIO through libjxl, executes it while the library initializes
# (hwy::platform::TimerResolution), killing the run with SIGILL before main. volflow never uses
# hwy's timers, so a preloaded definition of that one function is harmless.
HWY_SHIM = "namespace hwy::platform { double TimerResolution() { return 1e-9; } }\n"


def hwy_shim(volflow, out_dir):
    """Path of the preload library when volflow loads libhwy, else None. libhwy comes with
    OpenImageIO, which volflow loads with its image I/O module (engine/image_io_module.h) beside
    the program or in ../lib/volflow."""
    here = os.path.dirname(os.path.abspath(volflow))
    objects = [volflow] + [p for p in (os.path.join(here, "volflow_image_io.so"),
                                       os.path.join(here, "..", "lib", "volflow",
                                                    "volflow_image_io.so")) if os.path.exists(p)]
    deps = ""
    for obj in objects:
        try:
            deps += subprocess.run(["ldd", obj], stdout=subprocess.PIPE, text=True).stdout
        except OSError:
            pass
    if "libhwy" not in deps:
        return None
    src = os.path.join(out_dir, "hwy_shim.cpp")
    lib = os.path.join(out_dir, "hwy_shim.so")
    with open(src, "w", encoding="utf-8") as f:
        f.write(HWY_SHIM)
    subprocess.run(["c++", "-shared", "-fPIC", "-O1", src, "-o", lib], check=True)
    return lib


def cachegrind(argv):
    ap = argparse.ArgumentParser(
        prog="plot.py cachegrind",
        description="Simulated L1/LL data-cache behaviour of one-thread frames against the tile "
                    "grid (the paper's Fig. 3), with valgrind, plus native frame times.")
    ap.add_argument("--volflow", required=True, help="the volflow binary")
    ap.add_argument("-o", "--output", required=True, help="output folder")
    ap.add_argument("--scene", default=None,
                    help="scene definition as JSON (default: {\"generator\": \"spx\"})")
    ap.add_argument("--method", default="zsweep")
    ap.add_argument("--size", default="512x512")
    ap.add_argument("--tiles", default="1x1,2x2,4x4,8x8,16x16,32x32,64x64")
    ap.add_argument("--cache", default=DEFAULT_CACHE,
                    help="valgrind cache geometry (default %(default)s: a 32 KiB L1 and a 1 MiB "
                         "last level standing for one core's L2; '' uses what valgrind reads "
                         "from the host, which in VMs can be nonsense)")
    ap.add_argument("--hwy-shim", choices=("auto", "off"), default="auto",
                    help="preload a stand-in for libhwy's timer calibration (see HWY_SHIM)")
    args = ap.parse_args(argv)

    out = os.path.abspath(args.output)
    os.makedirs(out, exist_ok=True)
    scene = json.loads(args.scene) if args.scene else {"generator": "spx"}
    scene["name"] = "scene"
    tilings = args.tiles.split(",")

    def config(path, size, tiles_list, repeats, warmup):
        with open(path, "w", encoding="utf-8") as f:
            json.dump({"name": "cachegrind", "warmup": warmup, "repeats": repeats,
                       "accuracy": False, "scenes": [scene],
                       "options": {"method": args.method, "threads": 1, "size": size},
                       "grid": {"tiles": tiles_list}}, f, indent=1)

    valgrind_env = dict(os.environ)
    if args.hwy_shim == "auto":
        shim = hwy_shim(args.volflow, out)
        if shim:
            valgrind_env["LD_PRELOAD"] = shim

    def bench(cfg, outdir, prefix):
        cmd = prefix + [args.volflow, "bench", cfg, "-o", outdir, "--overwrite", "--no-charts"]
        res = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                             env=valgrind_env if prefix else None)
        if res.returncode != 0:
            raise RuntimeError("failed (%d): %s\n%s" % (res.returncode, " ".join(cmd), res.stdout))
        return res

    # Native times, one thread, from the harness itself.
    native_cfg = os.path.join(out, "native.json")
    config(native_cfg, args.size, tilings, 3, 1)
    bench(native_cfg, os.path.join(out, "native"), [])
    native = {}
    for r in simulate_scheduling.load_records(os.path.join(out, "native")):
        if r.get("status") == "ok":
            native[r["params"]["tiles"]] = r["frame_seconds"]["median"]
        else:
            print("cachegrind: native run failed: %s" % r.get("error"))

    def valgrind(tiles, frames):
        tag = "%s.%dframes" % (tiles, frames)
        cfg = os.path.join(out, "cg-%s.json" % tag)
        config(cfg, args.size, [tiles], frames, 0)
        outfile = os.path.join(out, "cachegrind.%s.out" % tag)
        prefix = ["valgrind", "--tool=cachegrind", "--cache-sim=yes",
                  "--cachegrind-out-file=" + outfile] + args.cache.split()
        print("cachegrind: " + " ".join(prefix + [args.volflow, "bench", cfg, "-o", "..."]))
        bench(cfg, os.path.join(out, "cg-" + tag), prefix)
        return parse_cachegrind(outfile)

    # Cachegrind counts the whole process. Two frames minus one frame leaves exactly one frame
    # (face setup, queries, sweeps, compositing), with loading and the index build cancelled out.
    # (Callgrind's --toggle-collect cannot do this: TBB runs the tile tasks outside the caller's
    # call stack as callgrind sees it, so it drops them.)
    rows = []
    for tiles in tilings:
        one = valgrind(tiles, 1)
        two = valgrind(tiles, 2)
        ev = {k: max(0, two.get(k, 0) - one.get(k, 0)) for k in two}
        d_refs = ev.get("Dr", 0) + ev.get("Dw", 0)
        d1 = ev.get("D1mr", 0) + ev.get("D1mw", 0)
        ll = ev.get("DLmr", 0) + ev.get("DLmw", 0)
        rows.append({"tiles": tiles, "instructions": ev.get("Ir", 0), "data_refs": d_refs,
                     "d1_misses": d1, "ll_misses": ll,
                     "d1_miss_rate": d1 / d_refs if d_refs else 0.0,
                     "ll_miss_rate": ll / d_refs if d_refs else 0.0,
                     # the paper's (perfex) definition: 1 - L2 misses / L1 misses
                     "l2_hit_rate": 1.0 - ll / d1 if d1 else 1.0,
                     "native_frame_seconds": native.get(tiles)})
    with open(os.path.join(out, "cachegrind.csv"), "w", newline="", encoding="utf-8") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    for r in rows:
        print("cachegrind: tiles %-6s L2(LL) hit rate %6.2f%%  LL miss rate %.4f%%  D1 miss rate "
              "%.3f%%  native %s s" % (r["tiles"], 100 * r["l2_hit_rate"], 100 * r["ll_miss_rate"],
                                       100 * r["d1_miss_rate"], fmt_seconds(r["native_frame_seconds"])))

    plt = pyplot()
    fig, (ax_t, ax_c) = plt.subplots(1, 2, figsize=(11, 4))
    xs = list(range(len(rows)))
    ax_t.plot(xs, [r["native_frame_seconds"] or float("nan") for r in rows], "o-")
    ax_t.set_ylabel("frame time, 1 thread, native [s]")
    ax_c.plot(xs, [100 * r["ll_miss_rate"] for r in rows], "o-", label="LL misses / data refs")
    ax_c.plot(xs, [100 * r["d1_miss_rate"] for r in rows], "s--", label="D1 misses / data refs")
    ax_c.set_ylabel("simulated miss rate [%]")
    ax_h = ax_c.twinx()
    ax_h.plot(xs, [100 * r["l2_hit_rate"] for r in rows], "k^:", label="L2 hit rate (paper's def.)")
    ax_h.set_ylabel("1 - LL misses / D1 misses [%]")
    handles = ax_c.get_legend_handles_labels()[0] + ax_h.get_legend_handles_labels()[0]
    ax_c.legend(handles=handles, fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.15),
                ncol=3)
    for ax in (ax_t, ax_c):
        ax.set_xticks(xs)
        ax.set_xticklabels([r["tiles"] for r in rows])
        ax.set_xlabel("tile grid")
        ax.grid(True, alpha=0.3)
    fig.suptitle("%s, %s, %s, one thread, one frame, valgrind --tool=cachegrind %s" % (
        args.method, args.size, json.dumps(scene), args.cache),
        fontsize=9)
    made = []
    save(fig, out, "cache_vs_tiling", made)
    print("cachegrind: wrote %s and cache_vs_tiling.png/.svg" % os.path.join(out, "cachegrind.csv"))
    return 0


def main(argv):
    if argv and argv[0] == "check":
        if len(argv) != 2:
            print(__doc__)
            return 2
        return check(argv[1])
    if argv and argv[0] == "cachegrind":
        return cachegrind(argv[1:])
    if len(argv) < 1 or argv[0].startswith("-"):
        print(__doc__)
        return 2
    for d in argv:
        make_charts(d)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))

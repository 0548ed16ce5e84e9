#!/usr/bin/env python3
"""bench/RESULTS.md and the README's result tables, from the result files under bench/results/.

  python3 bench/report.py [--results DIR] [--out FILE] [--readme FILE]

Reads every harness result folder (results.jsonl) and every micro-benchmark file
(micro/<name>.json, Google Benchmark's JSON) under the results folder, writes the results file, and
replaces in the README each block between `<!-- results:NAME begin -->` and
`<!-- results:NAME end -->` by the table NAME (a block whose data is missing says so). Nothing else
of the README changes. bench/regenerate.sh runs it after the benchmarks.
"""

import argparse
import json
import os
import re
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import plot  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
# The order in which the harness configs appear in the results file.
CONFIG_ORDER = ["paper-table1", "speed-vs-accuracy", "bricks", "indexes", "scaling", "quick"]


def machine_text(m):
    """CPU, cores, memory, OS, compiler, build type: the machine line of a record."""
    return "%s, %s logical cores (%s physical), %.1f GiB, %s, %s, %s build, oneTBB %s" % (
        m.get("cpu"), m.get("logical_cores"), m.get("physical_cores"),
        (m.get("memory_bytes") or 0) / 2**30, m.get("os"), m.get("compiler"), m.get("build_type"),
        m.get("tbb"))


def commit_text(m):
    commit = (m.get("git_commit") or "")[:10] or "unknown"
    return "`%s`%s" % (commit, " plus uncommitted changes" if m.get("git_dirty") else "")


def run_span(records):
    times = sorted(r.get("time_utc", "") for r in records if r.get("time_utc"))
    if not times:
        return "unknown time"
    return times[0] if times[0][:16] == times[-1][:16] else "%s to %s" % (times[0], times[-1])


def load_text(records):
    loads = [r["load_average"] for r in records if isinstance(r.get("load_average"), (int, float))]
    if not loads:
        return ""
    return "; 1-minute load average %.1f–%.1f when the points started" % (min(loads), max(loads))


def harness_dirs(results):
    found = [d for d in os.listdir(results)
             if os.path.isfile(os.path.join(results, d, "results.jsonl"))]
    return sorted(found, key=lambda d: (CONFIG_ORDER.index(d) if d in CONFIG_ORDER else 99, d))


def latest_records(path):
    """The last record of each point, as the harness's CSV has them."""
    records, _ = plot.load_ok(path)
    latest = {}
    for r in records:
        latest[r.get("point")] = r
    return list(latest.values())


def read_text(path):
    with open(path, encoding="utf-8") as f:
        return f.read()


def demote(markdown):
    """A chart script's Markdown with its headings one level lower and its first heading dropped."""
    lines = markdown.strip().splitlines()
    if lines and lines[0].startswith("# "):
        lines = lines[1:]
    return "\n".join("#" + l if l.startswith("#") else l for l in lines).strip()


def config_section(results, name):
    path = os.path.join(results, name)
    records = latest_records(path)
    ok = [r for r in records if r.get("status") == "ok"]
    config = {}
    if os.path.isfile(os.path.join(path, "config.json")):
        config = json.loads(read_text(os.path.join(path, "config.json")))
    machine = next((r["machine"] for r in records if r.get("machine")), {})
    status = {}
    for r in records:
        status[r.get("status")] = status.get(r.get("status"), 0) + 1
    out = ["## `%s`" % name, "", config.get("description", ""), "",
           "%d points (%s), commit %s, %s%s. Records: `bench/results/%s/results.jsonl`; every "
           "point: `bench/results/%s/charts/summary.md`." % (
               len(records), ", ".join("%d %s" % (v, k) for k, v in sorted(status.items())),
               commit_text(machine), run_span(records), load_text(records), name, name), ""]
    failed = [r for r in records if r.get("status") != "ok"]
    if failed:
        reasons = {}
        for r in failed:
            reasons.setdefault((r.get("status"), (r.get("error") or "")[:120]), []).append(r)
        out += ["Not measured:", ""]
        for (st, why), rs in sorted(reasons.items()):
            out.append("- %d %s: %s" % (len(rs), st, why.replace("|", "/")))
        out.append("")
    for fragment in ("table1.md", "peers.md"):
        text = plot.table1(ok, records) if fragment == "table1.md" else plot.peers_table(ok)
        if text:
            out += [demote(text), ""]
    charts = os.path.join(path, "charts")
    if os.path.isdir(charts):
        for png in sorted(f for f in os.listdir(charts) if f.endswith(".png")):
            out += ["![%s](results/%s/charts/%s)" % (png[:-4], name, png), ""]
    return "\n".join(out)


def micro_files(results):
    micro = os.path.join(results, "micro")
    if not os.path.isdir(micro):
        return []
    return sorted(os.path.join(micro, f) for f in os.listdir(micro) if f.endswith(".json"))


def fmt_counter(v):
    if abs(v) >= 1e9:
        return "%.3gG" % (v / 1e9)
    if abs(v) >= 1e6:
        return "%.3gM" % (v / 1e6)
    if abs(v) >= 1e3:
        return "%.3gk" % (v / 1e3)
    return "%.3g" % v


# Google Benchmark's fields that are not counters.
BENCHMARK_FIELDS = {"name", "family_index", "per_family_instance_index", "run_name", "run_type",
                    "repetitions", "repetition_index", "threads", "iterations", "real_time",
                    "cpu_time", "time_unit", "aggregate_name", "aggregate_unit", "error_occurred",
                    "error_message", "label"}


def micro_rows(path):
    """(name, real time with unit, counters) of each run; medians when the run was repeated."""
    data = json.loads(read_text(path))
    runs = data.get("benchmarks", [])
    if any(b.get("run_type") == "aggregate" for b in runs):
        runs = [b for b in runs if b.get("aggregate_name") == "median"]
    rows = []
    for b in runs:
        counters = {k: v for k, v in b.items()
                    if k not in BENCHMARK_FIELDS and isinstance(v, (int, float))}
        name = b.get("run_name", b["name"])
        rows.append((name, "%.4g %s" % (b["real_time"], b.get("time_unit", "ns")), counters))
    return data.get("context", {}), rows


def micro_section(path):
    context, rows = micro_rows(path)
    name = os.path.basename(path)[:-5]
    out = ["## `%s`" % name, "",
           "`bench/%s.cpp` (Google Benchmark), %s, load average %s; file "
           "`bench/results/micro/%s.json`." % (
               name, context.get("date", "unknown time"),
               ", ".join("%.1f" % v for v in context.get("load_avg", [])) or "unknown", name), ""]
    families = {}
    for row in rows:
        families.setdefault(row[0].split("/")[0], []).append(row)
    for family, fam_rows in families.items():
        keys = sorted({k for r in fam_rows for k in r[2]})
        out.append("| %s | time | %s |" % (family, " | ".join(keys)))
        out.append("|" + "---|" * (2 + len(keys)))
        for n, t, counters in fam_rows:
            out.append("| %s | %s | %s |" % (
                n[len(family) + 1:] or n, t,
                " | ".join(fmt_counter(counters[k]) if k in counters else "" for k in keys)))
        out.append("")
    return "\n".join(out)


def cachegrind_section(results):
    path = os.path.join(results, "cachegrind")
    csv_path = os.path.join(path, "cachegrind.csv")
    if not os.path.isfile(csv_path):
        return None
    import csv
    with open(csv_path, newline="", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        return None
    head = "| tiles | " + " | ".join(r["tiles"] for r in rows) + " |"
    out = ["## Cache behaviour against tiling (`cachegrind`)", "",
           "`valgrind --tool=cachegrind`, one thread, one ZSWEEP frame (a two-frame run minus a "
           "one-frame run), as `bench/regenerate.sh cachegrind` runs it: the built-in SPX-style "
           "mesh at 256², simulated 32 KiB L1 and 1 MiB last level; "
           "`bench/results/cachegrind/cachegrind.csv`.", "",
           head, "|" + "---|" * (1 + len(rows)),
           "| L2 hit rate (1 - LL misses / D1 misses) | " + " | ".join(
               "%.1f%%" % (100 * float(r["l2_hit_rate"])) for r in rows) + " |",
           "| LL misses per data reference | " + " | ".join(
               "%.3g%%" % (100 * float(r["ll_miss_rate"])) for r in rows) + " |",
           "| D1 misses per data reference | " + " | ".join(
               "%.3g%%" % (100 * float(r["d1_miss_rate"])) for r in rows) + " |",
           "| instructions (M) | " + " | ".join(
               "%.0f" % (float(r["instructions"]) / 1e6) for r in rows) + " |", ""]
    for png in sorted(f for f in os.listdir(path) if f.endswith(".png")):
        out += ["![%s](results/cachegrind/%s)" % (png[:-4], png), ""]
    return "\n".join(out)


def head_commit():
    try:
        return subprocess.run(["git", "-C", ROOT, "rev-parse", "--short=10", "HEAD"],
                              capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def results_file(results):
    dirs = harness_dirs(results)
    machines = []
    for d in dirs:
        machines += [r["machine"] for r in latest_records(os.path.join(results, d))
                     if r.get("machine")]
    commits = sorted({(m.get("git_commit") or "")[:10] for m in machines} - {""})
    lines = ["# Performance and accuracy results", "",
             "Generated by `bench/regenerate.sh` (which runs the benchmarks, then "
             "`bench/report.py`) from the result files under `bench/results/`; edit those scripts, "
             "not this file. Written at commit `%s`." % head_commit(), ""]
    if machines:
        lines += ["Machine: %s." % machine_text(machines[-1]), ""]
        lines += ["Measured at commit%s %s (each section names its own)." % (
            "s" if len(commits) > 1 else "", ", ".join("`%s`" % c for c in commits)), ""]
    lines += ["This machine's speed drifts by up to 2× within minutes and it may have been shared "
              "while these ran (each section gives the load); compare ratios within one section, "
              "not across sections. Errors do not depend on the load.", "",
              "Regenerate: `bench/regenerate.sh` (all shipped configs and micro-benchmarks) or "
              "`bench/regenerate.sh CONFIG...` (see `bench/README.md`).", ""]
    for d in dirs:
        lines += [config_section(results, d), ""]
    for path in micro_files(results):
        lines += [micro_section(path), ""]
    cache = cachegrind_section(results)
    if cache:
        lines += [cache, ""]
    return "\n".join(lines).rstrip() + "\n"


# README blocks -----------------------------------------------------------------------------------

def best(rows, key=plot.frame_median):
    rows = [r for r in rows if key(r) is not None]
    return min(rows, key=key) if rows else None


def block_methods(results):
    """Every method x integrator on the real SPX at 512^2: fastest time and its error."""
    path = os.path.join(results, "speed-vs-accuracy")
    if not os.path.isdir(path):
        return None
    ok = [r for r in latest_records(path) if r.get("status") == "ok"]
    rows = [r for r in ok if r.get("scene") == "spx" and r.get("width") == 512
            and not str(plot.params(r).get("method", "")).startswith("vtk-")]
    if not rows:
        return None
    groups = {}
    for r in rows:
        p = plot.params(r)
        groups.setdefault((p.get("method"), p.get("integrator")), []).append(r)
    out = ["| method | integrator | threads | seconds (median) | RMSE | max abs |",
           "|---|---|---|---|---|---|"]
    for (method, integrator), rs in sorted(groups.items()):
        r = best(rs)
        a = r.get("accuracy") or {}
        out.append("| %s | %s | %s | %s | %s | %s |" % (
            method, integrator, plot.threads_of(r), plot.fmt_seconds(plot.frame_median(r)),
            "%.2g" % a["rmse"] if "rmse" in a else "–",
            "%.2g" % a["max_abs"] if "max_abs" in a else "–"))
    m = rows[0]["machine"]
    out += ["", "SPX (12,936 tets) at 512², `bench/configs/speed-vs-accuracy.json`, error against "
            "the exact reference; commit %s, %s." % (commit_text(m), run_span(rows))]
    return "\n".join(out)


def block_table1(results):
    """ZSWEEP seconds per frame by mesh and size on the most threads run, beside the paper's."""
    path = os.path.join(results, "paper-table1")
    if not os.path.isdir(path):
        return None
    records = latest_records(path)
    ok = [r for r in records if r.get("status") == "ok"]
    if not ok:
        return None
    threads = max(plot.threads_of(r) for r in ok)
    cells = {}
    for r in ok:
        if plot.threads_of(r) != threads:
            continue
        level = int(r.get("scene_def", {}).get("subdivide", 0))
        key = (r["width"], level)
        if key not in cells or plot.frame_median(r) < plot.frame_median(cells[key]):
            cells[key] = r
    sizes = sorted({k[0] for k in cells})
    out = ["| mesh (tets) | " + " | ".join("%d² ours | %d² paper" % (s, s) for s in sizes) + " |",
           "|---|" + "---|---|" * len(sizes)]
    for level, column in enumerate(plot.TABLE1_COLUMNS):
        cols = []
        for s in sizes:
            r = cells.get((s, level))
            paper = plot.PAPER_TABLE1.get(s, {}).get(threads)
            cols.append(plot.fmt_seconds(plot.frame_median(r)) if r else "–")
            cols.append("*%s*" % plot.fmt_seconds(paper[level]) if paper else "–")
        out.append("| %s (%s) | %s |" % (column, "{:,}".format(plot.PAPER_TETS[level]),
                                          " | ".join(cols)))
    m = ok[0]["machine"]
    out += ["", "Seconds per frame, ZSWEEP exact, octree, 16×16 tiles, %d threads (*paper*: %d "
            "processors of a 400 MHz SGI Origin 3000); `bench/configs/paper-table1.json`, commit "
            "%s, %s." % (threads, threads, commit_text(m), run_span(ok))]
    return "\n".join(out)


def block_peers(results):
    """Each VTK peer beside our fastest run at equal or lower error (speed-vs-accuracy, bricks)."""
    lines = []
    for name in ("speed-vs-accuracy", "bricks"):
        path = os.path.join(results, name)
        if not os.path.isdir(path):
            continue
        ok = [r for r in latest_records(path) if r.get("status") == "ok"]
        text = plot.peers_table(ok)
        if text:
            table = [l for l in text.splitlines() if l.startswith("|")]
            # The README keeps the 512x512 rows; RESULTS.md has every size.
            rows = [l for l in table[2:] if l.split("|")[2].strip() == "512x512"]
            lines += (table[:2] if not lines else []) + rows
    if not lines:
        return None
    return "\n".join(lines + ["", "From `bench/configs/speed-vs-accuracy.json` and "
                              "`bench/configs/bricks.json` (VTK 9.1 through "
                              "`bench/peers/vtk_peer.py`); *ours* is our fastest run on the same "
                              "scene and size with RMSE at most the peer's; other sizes in `bench/RESULTS.md`."])


def block_micro(results, name, pattern, keys=None):
    path = os.path.join(results, "micro", name + ".json")
    if not os.path.isfile(path):
        return None
    context, rows = micro_rows(path)
    rows = [r for r in rows if re.search(pattern, r[0])]
    if not rows:
        return None
    present = {k for r in rows for k in r[2]}
    keys = [k for k in keys if k in present] if keys else sorted(present)
    out = ["| benchmark | time | %s |" % " | ".join(keys), "|" + "---|" * (2 + len(keys))]
    for n, t, counters in rows:
        out.append("| %s | %s | %s |" % (n, t, " | ".join(
            fmt_counter(counters[k]) if k in counters else "" for k in keys)))
    out += ["", "`bench/%s.cpp`, %s; `bench/results/micro/%s.json`." % (
        name, context.get("date", "unknown time"), name)]
    return "\n".join(out)


BLOCKS = {
    "table1": block_table1,
    "methods": block_methods,
    "peers": block_peers,
    "zsweep-micro": lambda results: block_micro(results, "zsweep_bench", r"^spx",
                                                ["tets", "tets_per_s", "imbalance"]),
    "raycast-micro": lambda results: block_micro(results, "raycast_bench", r"^spx",
                                                 ["tets", "tets_per_s", "build_s", "imbalance"]),
    "bricks-micro": lambda results: block_micro(
        results, "bricks_bench", r"^BM_(BrickCasting|Blending)",
        ["samples_per_s", "samples_per_cpu_s", "cores_busy", "bytes_per_second"]),
    "index-micro": lambda results: block_micro(
        results, "index_bench", r"^(build|query)/spx64/",
        ["bytes", "returned_per_tile", "superset_ratio"]),
}

BLOCK_RE = re.compile(r"(<!-- results:([a-z0-9-]+) begin -->\n)(.*?)(<!-- results:\2 end -->)", re.S)


def fill_readme(readme, results):
    text = read_text(readme)
    unknown = []

    def replace(match):
        name = match.group(2)
        make = BLOCKS.get(name)
        if make is None:
            unknown.append(name)
            return match.group(0)
        body = make(results) or ("*No result file holds this table yet: run `bench/regenerate.sh`.*")
        return match.group(1) + body.rstrip() + "\n" + match.group(4)

    new = BLOCK_RE.sub(replace, text)
    if unknown:
        raise SystemExit("report: %s: unknown results blocks %s (known: %s)" % (
            readme, ", ".join(unknown), ", ".join(sorted(BLOCKS))))
    if new != text:
        with open(readme, "w", encoding="utf-8") as f:
            f.write(new)
    return len(BLOCK_RE.findall(text))


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--results", default=os.path.join(HERE, "results"))
    ap.add_argument("--out", default=os.path.join(HERE, "RESULTS.md"))
    ap.add_argument("--readme", default=os.path.join(ROOT, "README.md"))
    args = ap.parse_args(argv)
    text = results_file(args.results)
    with open(args.out, "w", encoding="utf-8") as f:
        f.write(text)
    blocks = fill_readme(args.readme, args.results) if os.path.isfile(args.readme) else 0
    print("report: %s written; %d README blocks filled" % (args.out, blocks))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))

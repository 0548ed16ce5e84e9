#!/usr/bin/env python3
"""Dynamic tile scheduling simulated on P workers from measured per-tile costs.

The paper's workers take tiles from a shared queue in tile order: each free worker takes the next
tile. That is greedy list scheduling, simulated here exactly: the makespan on P workers is when
the last worker finishes, and the parallel efficiency is sum(costs) / (P * makespan). Only the
tile phase is simulated; work done once per frame outside the tiles (face setup) is left out and
reported beside it, so the prediction is an upper bound for the whole frame.

Usage: python3 bench/simulate_scheduling.py RESULTS_DIR [--max-workers 64]
Prints one line per (run, P) and writes RESULTS_DIR/charts/scheduling.csv.
"""

import argparse
import csv
import heapq
import json
import os
import sys

# The paper's measured efficiency at 16 processors (parallel-zsweep.txt): "a parallel efficiency
# of 83% on 16 processors" (abstract) and, for the Post with 16-by-16 tiles, a speed-up of 13.5
# at 1024^2, "approximately 84% efficiency" (section 4.2; at 512^2 it was 12.3, i.e. 77%).
PAPER_EFFICIENCY_AT_16 = (0.83, 13.5 / 16.0)


def makespan(costs, workers, order=None):
    """Finish time of greedy list scheduling: each tile, in order, goes to the earliest-free worker."""
    if workers < 1:
        raise ValueError("workers must be >= 1")
    free = [(0.0, w) for w in range(workers)]  # (time the worker is free, worker id)
    heapq.heapify(free)
    for index in order if order is not None else range(len(costs)):
        t, w = heapq.heappop(free)
        heapq.heappush(free, (t + costs[index], w))
    return max(t for t, _ in free)


def efficiency(costs, workers, order=None):
    total = sum(costs)
    if total <= 0:
        return 1.0
    return total / (workers * makespan(costs, workers, order))


def largest_first(costs):
    """Tiles by decreasing cost (LPT): what a cost-aware scheduler could reach."""
    return sorted(range(len(costs)), key=lambda i: -costs[i])


def load_records(results_dir):
    path = os.path.join(results_dir, "results.jsonl")
    latest = {}
    order = []
    with open(path, encoding="utf-8") as f:
        for line in f:
            line = line.strip()
            if not line:
                continue
            try:
                r = json.loads(line)
            except json.JSONDecodeError:
                continue  # a line torn by an interrupted run
            pid = r.get("point")
            if pid not in latest:
                order.append(pid)
            latest[pid] = r
    return [latest[p] for p in order]


def runs_with_tile_costs(records):
    """One run per (scene, size, method, tiles): the one with the fewest threads, whose tile
    costs are least disturbed by memory contention."""
    best = {}
    for r in records:
        if r.get("status") != "ok" or not r.get("work_item_seconds"):
            continue
        params = r.get("params", {})
        key = (r.get("scene"), r.get("width"), r.get("height"), params.get("method"),
               params.get("tiles"), params.get("tile_size"), params.get("index"),
               params.get("integrator"))
        if key not in best or r.get("threads_effective", r.get("threads", 1)) < best[key].get(
                "threads_effective", best[key].get("threads", 1)):
            best[key] = r
    return list(best.values())


def simulate(records, max_workers=64):
    """Rows of dicts: run description, P, efficiency in tile order and largest first."""
    rows = []
    for r in runs_with_tile_costs(records):
        costs = [float(c) for c in r["work_item_seconds"]]
        lpt = largest_first(costs)
        params = r.get("params", {})
        label = "%s %dx%d %s tiles %s" % (r.get("scene"), r.get("width"), r.get("height"),
                                          params.get("method"), params.get("tiles"))
        frame = r.get("frame_seconds", {}).get("median", 0.0)
        for p in range(1, max_workers + 1):
            rows.append({
                "run": label,
                "point": r.get("point"),
                "tiles": len(costs),
                "measured_threads": r.get("threads_effective", r.get("threads")),
                "tile_seconds_sum": sum(costs),
                "frame_seconds_median": frame,
                "workers": p,
                "efficiency_tile_order": efficiency(costs, p),
                "efficiency_largest_first": efficiency(costs, p, lpt),
            })
    return rows


def write_csv(rows, path):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    fields = ["run", "point", "tiles", "measured_threads", "tile_seconds_sum",
              "frame_seconds_median", "workers", "efficiency_tile_order",
              "efficiency_largest_first"]
    with open(path, "w", newline="", encoding="utf-8") as f:
        w = csv.DictWriter(f, fieldnames=fields)
        w.writeheader()
        for row in rows:
            w.writerow(row)


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("results_dir")
    ap.add_argument("--max-workers", type=int, default=64)
    args = ap.parse_args(argv)
    rows = simulate(load_records(args.results_dir), args.max_workers)
    if not rows:
        print("simulate_scheduling: no run recorded per-tile costs (work_item_seconds)")
        return 0
    out = os.path.join(args.results_dir, "charts", "scheduling.csv")
    write_csv(rows, out)
    for row in rows:
        if row["workers"] in (1, 2, 4, 8, 16, 32, 64):
            print("%-50s P=%-3d tile order %5.1f%%  largest first %5.1f%%" % (
                row["run"], row["workers"], 100 * row["efficiency_tile_order"],
                100 * row["efficiency_largest_first"]))
    print("paper at P=16: %.0f%%-%.0f%%; wrote %s" % (
        100 * PAPER_EFFICIENCY_AT_16[0], 100 * PAPER_EFFICIENCY_AT_16[1], out))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))

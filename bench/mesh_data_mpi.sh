#!/usr/bin/env bash
# Mesh data mode against image mode and one node on local MPI ranks: the real SPX subdivided
# LEVELS times (2: SPX×64, 3: SPX×512), bench/scenes/spx.json's camera and transfer function, one
# thread per rank. Prints per run the frame seconds, the largest and mean peak RSS of the ranks,
# the duplicated cells and the max abs error against the one-node zsweep image, and writes
# OUT/summary.csv. Timing on a shared machine: compare only runs made together.
#   bench/mesh_data_mpi.sh OUT [LEVELS=2] [SIZE=512] [RANKS="1 2 4 8"] [PIECES=64]
set -euo pipefail
out=$1
levels=${2:-2}
size=${3:-512}
ranks=${4:-"1 2 4 8"}
pieces=${5:-64}
here=$(cd "$(dirname "$0")" && pwd)
volflow=${VOLFLOW:-$here/../build/release/apps/volflow}
spx=${SPX:-$here/../../shared/data/real/spx/spx.off}
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
export OMPI_MCA_btl_vader_single_copy_mechanism=none
mkdir -p "$out"
"$volflow" mesh subdivide "$spx" -o "$out/mesh.vtu" --levels "$levels"
"$volflow" mesh convert "$out/mesh.vtu" -o "$out/mesh.pvtu" --pieces "$pieces"
python3 - "$here/scenes/spx.json" "$out" "$size" <<'PY'
import json, sys
scene = json.load(open(sys.argv[1]))
for name in ("mesh.vtu", "mesh.pvtu"):
    scene["mesh"] = name
    scene["image"] = {"width": int(sys.argv[3]), "height": int(sys.argv[3])}
    json.dump(scene, open(f"{sys.argv[2]}/{name.replace('.', '_')}.json", "w"), indent=1)
PY
"$volflow" render "$out/mesh_vtu.json" --threads 1 -o "$out/single.exr" --stats "$out/single.json"
for n in $ranks; do
  for mode in image data; do
    scene=$out/mesh_vtu.json
    [ "$mode" = data ] && scene=$out/mesh_pvtu.json
    mpirun -np "$n" --oversubscribe --bind-to none "$volflow" render "$scene" --threads 1 \
      --distribute "$mode" -o "$out/$mode$n.exr" --stats "$out/$mode$n.json"
    "$volflow" compare "$out/single.exr" "$out/$mode$n.exr" > "$out/$mode$n.compare.json" || true
  done
done
python3 - "$out" "$ranks" <<'PY'
import json, sys
out, ranks = sys.argv[1], sys.argv[2].split()
single = json.load(open(f"{out}/single.json"))
rows = [("one node", 1, single["summary"]["mean_render_seconds"],
         single["summary"]["peak_rss_bytes"], single["summary"]["peak_rss_bytes"], 0.0, 0.0)]
for n in ranks:
    for mode in ("image", "data"):
        s = json.load(open(f"{out}/{mode}{n}.json"))
        c = json.load(open(f"{out}/{mode}{n}.compare.json"))
        rss = [r["peak_rss_bytes"] for r in s["rank_stats"]]
        rows.append((mode, int(n), s["summary"]["mean_render_seconds"], max(rss),
                     sum(rss) / len(rss), s["summary"].get("cells_duplicated_fraction", 0.0),
                     c["max_abs"]))
with open(f"{out}/summary.csv", "w") as f:
    f.write("mode,ranks,frame_seconds,max_rank_rss_mb,mean_rank_rss_mb,duplicated,max_abs\n")
    for m, n, t, rmax, rmean, dup, err in rows:
        f.write(f"{m},{n},{t:.3f},{rmax/2**20:.0f},{rmean/2**20:.0f},{dup:.4f},{err:.2e}\n")
print("| mode | ranks | frame s | max rank RSS MiB | mean rank RSS MiB | duplicated | max abs |")
print("|---|---|---|---|---|---|---|")
for m, n, t, rmax, rmean, dup, err in rows:
    print(f"| {m} | {n} | {t:.2f} | {rmax/2**20:.0f} | {rmean/2**20:.0f} | {100*dup:.1f}% | {err:.1e} |")
PY

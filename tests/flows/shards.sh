#!/usr/bin/env bash
# Runs `shyway flows` on one OD file as a single run and as N shard processes plus
# `shyway flows merge`, for each N given, and checks that the merged files equal the single
# run's byte for byte (what the Kubernetes Indexed Job in docker/k8s/flows-job.yaml does
# on a cluster). Prints the wall time of each.
#
#   cargo build --release -p shyway-server
#   tests/flows/shards.sh                      # 400 pairs, N = 2 4
#   PAIRS=3000 SHARDS="1 2 4" tests/flows/shards.sh
#   PAIRS=10000 FLOWS_ARGS="--bc-percent 25" NO_GROUP=1 tests/flows/shards.sh
#
# Env: SHYWAY_BIN (default target/release/shyway), PAIRS, SHARDS, OUT, PROFILE, CORES,
# FLOWS_ARGS (more `shyway flows` options for every run), NO_GROUP=1 (also time a single
# run with `--no-group` and check it gives the same files).
set -euo pipefail
cd "$(dirname "$0")/../.."
BIN=${SHYWAY_BIN:-target/release/shyway}
PAIRS=${PAIRS:-400}
SHARDS=${SHARDS:-"2 4"}
OUT=${OUT:-artifacts/flows-shards}
PROFILE=${PROFILE:-type2}
CORES=${CORES:-$(nproc)}
read -r -a EXTRA <<< "${FLOWS_ARGS:-}"
NO_GROUP=${NO_GROUP:-}
[ -x "$BIN" ] || { echo "no $BIN: cargo build --release -p shyway-server" >&2; exit 1; }
rm -rf "$OUT" && mkdir -p "$OUT"

# Scooter-like trips in central Milan: 60 stations, trips between two of them with 40 m
# of jitter and 1-5 riders, plus a few bad rows (off the map, unparseable).
awk -v n="$PAIRS" 'BEGIN {
  srand(42);
  for (s = 0; s < 60; s++) { lat[s] = 45.445 + rand() * 0.045; lon[s] = 9.150 + rand() * 0.070 }
  print "from_lat,from_lon,to_lat,to_lon,trips,id";
  for (i = 0; i < n; i++) {
    a = int(rand() * 60); b = int(rand() * 60); if (a == b) b = (b + 1) % 60;
    j = 0.0004;
    printf "%.6f,%.6f,%.6f,%.6f,%d,t%d\n", lat[a] + (rand() - .5) * j, lon[a] + (rand() - .5) * j,
      lat[b] + (rand() - .5) * j, lon[b] + (rand() - .5) * j, 1 + int(rand() * 5), i;
  }
  print "46.5,9.19,45.46,9.19,1,off-map"; print "45.46,nine,45.47,9.19,1,bad";
}' > "$OUT/od.csv"

now() { date +%s.%N; }
# CPU seconds (user + system) of a command, written to the file $1: on a shared machine wall
# times follow the load, CPU times much less.
cpu() { local f=$1; shift; /usr/bin/time -f '%U %S' -o "$f" "$@"; }
cpu_sum() { awk '{ s += $1 + $2 } END { printf "%.1f", s }' "$@"; }
FILES="part.json flows.geojson edges.csv pairs.csv rows.csv summary.md"
t0=$(now)
cpu "$OUT/single.cpu" "$BIN" flows --od "$OUT/od.csv" --profile "$PROFILE" --column 2 \
  --out "$OUT/single" --threads "$CORES" --no-png "${EXTRA[@]}" 2> "$OUT/single.log"
t1=$(now)
printf 'single run (%s threads): %.1f s wall, %s s CPU; %s\n' "$CORES" "$(echo "$t1 - $t0" | bc)" \
  "$(cpu_sum "$OUT/single.cpu")" \
  "$(grep -o '[0-9]* betweenness computations, [0-9]* cache hits' "$OUT/single.log")"
# same_as_single DIR: "yes" when every output file in DIR equals the single run's, else "no"
# (the differing files on stderr)
same_as_single() {
  local same=yes f
  for f in $FILES; do
    cmp -s "$OUT/single/$f" "$1/$f" || { same=no; echo "  $f differs" >&2; }
  done
  echo "$same"
}
status=0
if [ -n "$NO_GROUP" ]; then
  t0=$(now)
  cpu "$OUT/no-group.cpu" "$BIN" flows --od "$OUT/od.csv" --profile "$PROFILE" --column 2 \
    --out "$OUT/no-group" --threads "$CORES" --no-png --no-group "${EXTRA[@]}" \
    2> "$OUT/no-group.log"
  t1=$(now)
  same=$(same_as_single "$OUT/no-group")
  printf 'single run --no-group (%s threads): %.1f s wall, %s s CPU; %s; same files: %s\n' \
    "$CORES" "$(echo "$t1 - $t0" | bc)" "$(cpu_sum "$OUT/no-group.cpu")" \
    "$(grep -o '[0-9]* betweenness computations, [0-9]* cache hits' "$OUT/no-group.log")" "$same"
  [ "$same" = yes ] || status=1
fi
for n in $SHARDS; do
  threads=$(( CORES / n )); [ "$threads" -ge 1 ] || threads=1
  t0=$(now)
  pids=()
  for ((k = 0; k < n; k++)); do
    cpu "$OUT/n$n-part$k.cpu" "$BIN" flows --od "$OUT/od.csv" --profile "$PROFILE" --column 2 --shard "$k/$n" \
      --out "$OUT/n$n/part$k" --threads "$threads" --no-png "${EXTRA[@]}" \
      2> "$OUT/n$n-part$k.log" &
    pids+=($!)
  done
  for p in "${pids[@]}"; do wait "$p"; done
  parts=()
  for ((k = 0; k < n; k++)); do parts+=("$OUT/n$n/part$k"); done
  "$BIN" flows merge --out "$OUT/n$n/merged" --no-png "${parts[@]}" 2> "$OUT/n$n-merge.log"
  t1=$(now)
  same=$(same_as_single "$OUT/n$n/merged")
  printf '%d shard processes (%d threads each) + merge: %.1f s wall, %s s CPU, merged == single: %s\n' \
    "$n" "$threads" "$(echo "$t1 - $t0" | bc)" "$(cpu_sum "$OUT"/n"$n"-part*.cpu)" "$same"
  [ "$same" = yes ] || status=1
done
exit $status

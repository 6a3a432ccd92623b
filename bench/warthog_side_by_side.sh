#!/usr/bin/env bash
# Our A* next to Warthog's (ShortestPathLab/warthog-core, the research library the brief
# compares against) on every map of tests/data/movingai: each planner solves every query of the
# map's .scen file, timing each search alone, and the summed search time is divided by the
# summed expansions. Warthog is not part of this project: build it yourself, outside the repo,
# and pass its `warthog` binary; nothing of it is copied here.
#
#   git clone https://github.com/ShortestPathLab/warthog-core /tmp/warthog-core
#   cmake -S /tmp/warthog-core -B /tmp/warthog-core/build -DCMAKE_BUILD_TYPE=Release
#   cmake --build /tmp/warthog-core/build -j 2
#   bench/warthog_side_by_side.sh /tmp/warthog-core/build/apps/warthog
#
# Both run one after the other on the same machine; run it when nothing else does and state the
# load average it prints. Expansion counts differ a little (tie-breaking among equal f), so the
# per-query time is shown as well. --checkopt makes Warthog check its lengths against the file.
set -euo pipefail
cd "$(dirname "$0")/.."
WARTHOG=${1:?usage: bench/warthog_side_by_side.sh PATH/TO/warthog}
PROBE=build/release/bench/search_probe
cmake -S . -B build/release -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build/release --target search_probe >/dev/null
echo "load average before: $(cut -d' ' -f1-3 /proc/loadavg)"
printf '%-16s %8s | %12s %9s %9s | %12s %9s %9s | %6s\n' map queries \
  "ours exp" "ns/exp" "us/query" "warthog exp" "ns/exp" "us/query" ratio
for m in tests/data/movingai/*.map; do
  name=$(basename "$m" .map)
  ours=$("$PROBE" astar-all "$name.map")
  q=$(awk '{print $2}' <<<"$ours")
  oe=$(awk '{print $4}' <<<"$ours")
  on=$(awk '{print $6}' <<<"$ours")
  # Warthog prints one line per query: id alg expanded generated reopen surplus heapops nanos ...
  read -r we wn wq < <("$WARTHOG" --alg astar --checkopt --scen "$m.scen" --map "$m" 2>/dev/null |
    awk 'NR > 1 { e += $3; n += $8; q += 1 } END { printf "%.0f %.0f %d\n", e, n, q }')
  [ "$wq" = "$q" ] || { echo "$name: warthog solved $wq of $q queries" >&2; exit 1; }
  awk -v n="$name" -v q="$q" -v oe="$oe" -v on="$on" -v we="$we" -v wn="$wn" 'BEGIN {
    printf "%-16s %8d | %12.0f %9.1f %9.1f | %12.0f %9.1f %9.1f | %6.2f\n", n, q, oe, on / oe,
      on / q / 1000, we, wn / we, wn / q / 1000, wn / on }'
done
echo "ratio = Warthog's summed search time / ours (above 1: ours is faster)"
echo "load average after: $(cut -d' ' -f1-3 /proc/loadavg)"

#!/usr/bin/env bash
# Bounded fuzzing of the scene loader: run.sh BUILD_DIR SECONDS
# Copies a seed corpus from ../shared/scenes at run time (glTF, GLB, OBJ under 256 KiB, the
# Khronos validator's invalid cases included) plus tests/fuzz/regressions, then runs libFuzzer for
# SECONDS and reports the executions. A crash, leak, timeout or out-of-memory fails the run and
# leaves the input in BUILD_DIR/fuzz-artifacts/ (add it to tests/fuzz/regressions once fixed).
set -euo pipefail
build=${1:?usage: run.sh BUILD_DIR SECONDS}
seconds=${2:-60}
here=$(cd "$(dirname "$0")" && pwd)
shared=$(cd "$here/../../.." && pwd)/shared
corpus="$build/fuzz-corpus"
artifacts="$build/fuzz-artifacts"
rm -rf "$corpus"
mkdir -p "$corpus" "$artifacts"
seeds=0
if [ -d "$shared/scenes" ]; then
  while IFS= read -r -d '' f; do
    cp "$f" "$corpus/seed-$seeds-$(basename "$f")"
    seeds=$((seeds + 1))
  done < <(find "$shared/scenes" -type f \( -name '*.gltf' -o -name '*.glb' -o -name '*.obj' \) -size -256k -print0 | sort -z)
else
  echo "fuzz: $shared/scenes is absent; starting from the regression inputs only"
fi
if [ -d "$here/regressions" ]; then
  for f in "$here"/regressions/*; do [ -f "$f" ] && cp "$f" "$corpus/" && seeds=$((seeds + 1)); done
fi
echo "fuzz: $seeds seed inputs, running for $seconds s"
log="$build/fuzz.log"
set +e
"$build/bin/fuzz_scene_loader" -max_total_time="$seconds" -timeout=20 -rss_limit_mb=2048 -max_len=262144 -seed=1 \
  -dict="$here/gltf_obj.dict" -print_final_stats=1 -artifact_prefix="$artifacts/" "$corpus" >"$log" 2>&1
rc=$?
set -e
execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || true)
rate=$(grep -o 'stat::average_exec_per_sec: *[0-9]*' "$log" | grep -o '[0-9]*$' || true)
if [ $rc -ne 0 ]; then
  tail -n 60 "$log"
  echo "fuzz: FAILED (exit $rc) after ${execs:-?} executions; inputs in $artifacts/"
  exit 1
fi
echo "fuzz: ${execs:-?} executions in $seconds s (${rate:-?}/s), $seeds seeds, no crash, leak or hang"

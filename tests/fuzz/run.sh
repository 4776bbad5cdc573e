#!/usr/bin/env bash
# Bounded fuzzing of every target: run.sh BUILD_DIR SECONDS [--merge]
# SECONDS is split evenly over the targets (fuzz_*.cpp, built by the asan-clang preset with
# OBSCURA_FUZZ=ON). Each starts from its kept corpus (tests/fuzz/corpus/NAME) and every crash
# reproducer (tests/fuzz/regressions/NAME), plus, for the scene loader, the small glTF/GLB/OBJ
# files of ../shared/scenes when present. The seed is random (FUZZ_SEED=N to repeat a run) and
# printed first. New inputs are written to BUILD_DIR/fuzz-corpus/NAME; with --merge they are then
# minimised into tests/fuzz/corpus/NAME (only inputs that add coverage), so the corpus accumulates.
# A crash, leak, timeout or out-of-memory fails the run and leaves the input in
# BUILD_DIR/fuzz-artifacts/: fix the cause, then add the input to tests/fuzz/regressions/NAME,
# where the FuzzReplay.NAME ctest replays it in every build.
set -euo pipefail
build=${1:?usage: run.sh BUILD_DIR SECONDS [--merge]}
seconds=${2:-60}
merge=${3:-}
here=$(cd "$(dirname "$0")" && pwd)
shared=$(cd "$here/../../.." && pwd)/shared
targets=(scene_loader obj_loader builtin_params args frame)
declare -A max_len=([scene_loader]=262144 [obj_loader]=65536 [builtin_params]=256 [args]=1024 [frame]=4096)
seed=${FUZZ_SEED:-$(od -An -N4 -tu4 /dev/urandom | tr -d ' ')}
per=$(( seconds / ${#targets[@]} ))
[ "$per" -ge 1 ] || per=1
echo "fuzz: seed $seed (FUZZ_SEED=$seed repeats this run), $per s for each of ${#targets[@]} targets"
artifacts="$build/fuzz-artifacts"
mkdir -p "$artifacts"
failed=0
for t in "${targets[@]}"; do
  work="$build/fuzz-corpus/$t"
  mkdir -p "$work"
  extra=()
  if [ "$t" = scene_loader ]; then
    if [ -d "$shared/scenes" ]; then
      seeds="$build/fuzz-seeds-shared"
      rm -rf "$seeds"
      mkdir -p "$seeds"
      n=0
      while IFS= read -r -d '' f; do cp "$f" "$seeds/$n-$(basename "$f")"; n=$((n + 1)); done \
        < <(find "$shared/scenes" -type f \( -name '*.gltf' -o -name '*.glb' -o -name '*.obj' \) -size -256k -print0 | sort -z)
      extra=("$seeds")
    else
      echo "fuzz: $shared/scenes is absent; the scene loader starts from its kept corpus only"
    fi
  fi
  log="$build/fuzz-$t.log"
  set +e
  "$build/bin/fuzz_$t" -max_total_time="$per" -timeout=20 -rss_limit_mb=2048 -max_len="${max_len[$t]}" -seed="$seed" \
    -dict="$here/gltf_obj.dict" -print_final_stats=1 -artifact_prefix="$artifacts/$t-" \
    "$work" "$here/corpus/$t" "$here/regressions/$t" "${extra[@]}" >"$log" 2>&1
  rc=$?
  set -e
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || true)
  rate=$(grep -o 'stat::average_exec_per_sec: *[0-9]*' "$log" | grep -o '[0-9]*$' || true)
  if [ $rc -ne 0 ]; then
    tail -n 60 "$log"
    echo "fuzz: $t FAILED (exit $rc) after ${execs:-?} executions, seed $seed; inputs in $artifacts/"
    failed=1
    continue
  fi
  echo "fuzz: $t: ${execs:-?} executions in $per s (${rate:-?}/s), $(ls "$work" | wc -l) new inputs kept in $work"
  if [ "$merge" = --merge ]; then
    "$build/bin/fuzz_$t" -merge=1 -max_len="${max_len[$t]}" "$here/corpus/$t" "$work" >"$log.merge" 2>&1
    echo "fuzz: $t: corpus now $(ls "$here/corpus/$t" | wc -l) files, $(du -sk "$here/corpus/$t" | cut -f1) KiB"
  fi
done
[ $failed -eq 0 ] || { echo "fuzz: FAILED (seed $seed)"; exit 1; }
echo "fuzz: no crash, leak or hang (seed $seed)"

#!/usr/bin/env bash
# Builds the libFuzzer targets (clang, AddressSanitizer + UndefinedBehaviorSanitizer) and runs
# each for SECONDS (default 60) on the corpus in fuzz/corpus/TARGET. New inputs go to a scratch
# corpus; --merge folds the ones that add coverage back into fuzz/corpus. A crash, leak, hang or
# allocation over the limit stops the run with the reproducer in fuzz/findings/.
# --plateau=WINDOW stops a target early once its edge coverage (libFuzzer's `cov`) has not grown
# for WINDOW seconds (SECONDS is then the cap) and says whether it got there. Every run writes the
# coverage over time to build-fuzz/timeline_TARGET.tsv (seconds, cov, ft, corpus size, executions,
# event: one `gain` row each time cov grew, then one `stop` row: how it ended and the total).
# --summary prints, from those timelines and without fuzzing, one Markdown row per target: cov at
# the start and at 60/300/600 s, where it went flat, when it stopped, executions, the verdict.
# Usage: scripts/fuzz.sh [SECONDS] [--merge] [--plateau=WINDOW] [TARGET...]
#        scripts/fuzz.sh --summary [TARGET...]
#        (targets: point_cloud mesh config joint_spec table implant study recording)
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
seconds=60
merge=0
plateau=0
summary=0
targets=()
for arg in "$@"; do
  case $arg in
    --merge) merge=1 ;;
    --plateau=[0-9]*) plateau=${arg#--plateau=} ;;
    --summary) summary=1 ;;
    -*) echo "fuzz.sh: unknown option '$arg'" >&2; exit 2 ;;
    [0-9]*) seconds=$arg ;;
    *) targets+=("$arg") ;;
  esac
done
known=(point_cloud mesh config joint_spec table implant study recording)
((${#targets[@]})) || targets=("${known[@]}")
for target in "${targets[@]}"; do
  [[ " ${known[*]} " == *" $target "* ]] || { echo "fuzz.sh: unknown target '$target' (expected one of: ${known[*]})" >&2; exit 2; }
done
out=${FUZZ_BUILD_DIR:-$here/build-fuzz}

# The plateau table of fuzz/README.md from the timelines of the last runs.
if ((summary)); then
  for target in "${targets[@]}"; do
    [[ -f $out/timeline_$target.tsv ]] || { echo "fuzz.sh: no timeline for $target ($out/timeline_$target.tsv): run it first" >&2; exit 2; }
  done
  echo "| target | cov at start | cov at 60 / 300 / 600 s | flat from (cov) | stopped | executions | per second | verdict |"
  echo "|---|---|---|---|---|---|---|---|"
  for target in "${targets[@]}"; do
    timeline=$out/timeline_$target.tsv
    awk -F'\t' -v target="$target" '
      NR == 1 { if ($6 != "event") { print "fuzz.sh: " FILENAME " has no event column (written by an older fuzz.sh): rerun " target > "/dev/stderr"; bad = 1; exit 2 } next }
      $6 == "gain" { t[++n] = $1; c[n] = $2 }
      $6 ~ /^stop/ { stop = $1; runs = $5; how = substr($6, 6) }
      function at(s,   i, v) { if (stop < s) return "—"; v = c[1]; for (i = 1; i <= n && t[i] <= s; ++i) v = c[i]; return v }
      END {
        if (bad) exit 2
        if (stop == "") { print "fuzz.sh: " FILENAME " has no stop row: the run did not finish" > "/dev/stderr"; exit 2 }
        verdict = how ~ /^plateau/ ? "**plateau** (" substr(how, 9) " s flat)" : how ~ /^cap/ ? "no plateau: still growing at the cap" : how ~ /^finding/ ? "stopped on a finding" : "ran its time"
        printf "| %s | %s | %s / %s / %s | %s s (%s) | %s s | %s | %s | %s |\n", target, c[1], at(60), at(300), at(600), t[n], c[n], stop, runs,
               (stop > 0 ? int(runs / stop + 0.5) : "—"), verdict
      }' "$timeline"
  done
  exit 0
fi
command -v clang++ >/dev/null || { echo "fuzz.sh: needs clang (apt-get install clang libclang-rt-14-dev)" >&2; exit 2; }

mkdir -p "$out" "$here/fuzz/findings"
# common/version.h as CMake would generate it (the project's version from CMakeLists.txt).
version=$(sed -n 's/^project(arthro VERSION \([0-9.]*\).*/\1/p' "$here/CMakeLists.txt")
mkdir -p "$out/generated/common"
sed "s/@PROJECT_VERSION@/$version/" "$here/common/version.h.in" > "$out/generated/common/version.h.new"
cmp -s "$out/generated/common/version.h.new" "$out/generated/common/version.h" || mv "$out/generated/common/version.h.new" "$out/generated/common/version.h"
rm -f "$out/generated/common/version.h.new"
flags=(-std=c++20 -O1 -g -fno-omit-frame-pointer -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
       -I"$here" -I"$out/generated" -I/usr/include/eigen3)
common_sources=(common/error.cpp common/file_name.cpp common/units.cpp common/progress.cpp common/atomic_file.cpp common/parallel.cpp common/read_file.cpp common/number_text.cpp
                mesh/point_cloud_io.cpp mesh/mesh_io.cpp mesh/internal/parse.cpp mesh/internal/ply_off.cpp mesh/internal/assimp_reader.cpp)
# has_findings TARGET: whether the target left a reproducer in fuzz/findings.
has_findings() { ls "$here/fuzz/findings/${1}_"* >/dev/null 2>&1; }
# run_fuzzer TARGET FUZZER ARGS...: runs the fuzzer, keeps its whole output in build-fuzz/fuzz_TARGET.log,
# the coverage over time in build-fuzz/timeline_TARGET.tsv, prints the lines that matter, and (with
# --plateau) interrupts it once cov has been flat for the window.
run_fuzzer() {
  local target=$1 fuzzer=$2; shift 2
  local log=$out/fuzz_$target.log timeline=$out/timeline_$target.tsv
  local start now line cov=0 last_gain=0 stopped=""
  printf -v start '%(%s)T' -1
  local ft=0 corpus=0 executions=0
  printf 'seconds\tcov\tft\tcorpus\texecutions\tevent\n' > "$timeline"
  : > "$log"
  exec 3< <(exec "$fuzzer" "$@" 2>&1)
  local pid=$!
  while :; do
    if IFS= read -r -t 5 line <&3; then
      printf '%s\n' "$line" >> "$log"
      printf -v now '%(%s)T' -1
      if [[ $line =~ ^#([0-9]+)[[:space:]]+[A-Z]+[[:space:]]+cov:\ ([0-9]+)\ ft:\ ([0-9]+)\ corp:\ ([0-9]+) ]]; then
        if ((BASH_REMATCH[2] > cov)); then
          cov=${BASH_REMATCH[2]}
          last_gain=$((now - start))
          printf '%s\t%s\t%s\t%s\t%s\tgain\n' "$last_gain" "$cov" "${BASH_REMATCH[3]}" "${BASH_REMATCH[4]}" "${BASH_REMATCH[1]}" >> "$timeline"
        fi
        ft=${BASH_REMATCH[3]} corpus=${BASH_REMATCH[4]} executions=${BASH_REMATCH[1]}
      fi
      if [[ $line =~ ^stat::number_of_executed_units:\ ([0-9]+) ]]; then executions=${BASH_REMATCH[1]}; fi
      if [[ $line =~ ^(#[0-9]+[[:space:]]*(DONE|INITED)|stat::number_of_executed_units|stat::average_exec_per_sec|==[0-9]+==ERROR|SUMMARY|artifact_prefix|Test\ unit\ written) ]]; then
        printf '%s\n' "$line"
      fi
    elif (($? <= 128)); then
      break   # end of the fuzzer's output
    fi
    printf -v now '%(%s)T' -1
    if ((plateau && cov > 0 && now - start - last_gain >= plateau)) && [[ -z $stopped ]]; then
      stopped=$((now - start))
      kill -INT "$pid" 2>/dev/null || true
    fi
  done
  exec 3<&-
  local rc=0
  wait "$pid" || rc=$?
  printf -v now '%(%s)T' -1
  # 0: ran its time; 72: interrupted by the plateau stop. Anything else without a reproducer
  # (the fuzzer did not start, ran out of memory before writing one) must not pass unseen.
  if ((rc != 0)) && ! [[ -n $stopped && $rc == 72 ]] && ! has_findings "$target"; then
    echo "fuzz_$target: the fuzzer exited with $rc and left no reproducer; its output is in $log" >&2
    exit 1
  fi
  local verdict="ran ${seconds}s" event=stop:time
  if ((plateau)); then
    if [[ -n $stopped ]]; then verdict="plateau: no new coverage from ${last_gain}s to ${stopped}s" event=stop:plateau:$plateau
    else verdict="no plateau: coverage still grew at ${last_gain}s of $((now - start))s" event=stop:cap; fi
  fi
  if has_findings "$target"; then verdict="stopped on a finding" event=stop:finding; fi
  printf '%s\t%s\t%s\t%s\t%s\t%s\n' "${stopped:-$((now - start))}" "$cov" "$ft" "$corpus" "$executions" "$event" >> "$timeline"
  echo "fuzz_$target: cov $cov, last gain at ${last_gain}s; $verdict"
}
# stale OBJ: no object, no dependency file, or a source or header it was compiled from is newer.
stale() {
  [[ -f $1 && -f $1.d ]] || return 0
  local dep
  for dep in $(sed -e 's/\\$//' -e 's/^[^:]*://' "$1.d"); do
    [[ $dep -nt $1 ]] && return 0
  done
  return 1
}
objects=()
# At most `jobs` compilers, links or fuzzers at once (FUZZ_JOBS, default the cores): each fuzzer
# is one process, so two side by side on two cores each still get their SECONDS.
jobs=${FUZZ_JOBS:-$(nproc)}
pending=()
# throttle: waits for the oldest background job once `jobs` are running; stops on its failure.
throttle() {
  while ((${#pending[@]} >= jobs)); do
    wait "${pending[0]}" || exit 1
    pending=("${pending[@]:1}")
  done
}
wait_all() {
  local pid
  for pid in "${pending[@]}"; do wait "$pid" || exit 1; done
  pending=()
}
implant_sources=(pipeline/implant_config.cpp mesh/implant/family.cpp mesh/implant/distal_humerus.cpp mesh/implant/radial_head.cpp mesh/implant/revolve.cpp
                 mesh/topology.cpp common/sha256.cpp)
study_sources=(pipeline/study_config.cpp pipeline/run_config.cpp export/process_profile.cpp optimize/optimizer.cpp optimize/sensitivity.cpp)
for src in "${common_sources[@]}" pipeline/config.cpp pipeline/joint_config.cpp common/csv.cpp imaging/goniometer.cpp imaging/triangle.cpp pipeline/recording_io.cpp "${implant_sources[@]}" "${study_sources[@]}"; do
  obj=$out/$(echo "$src" | tr '/' '_').o
  if stale "$obj"; then
    throttle
    clang++ "${flags[@]}" -MMD -MF "$obj.d" -c "$here/$src" -o "$obj" &
    pending+=($!)
  fi
  objects+=("$obj")
done
wait_all
for target in "${targets[@]}"; do
  libs=(-lassimp -lz -lpthread)
  extra=()
  [[ $target == config ]] && { libs+=(-lyaml-cpp); extra=("$out/pipeline_config.cpp.o"); }
  if [[ $target == joint_spec ]]; then
    # The spec reader reads a fitted articular surface's parameter file (pipeline/implant_config.cpp).
    libs+=(-lyaml-cpp)
    extra=("$out/pipeline_config.cpp.o" "$out/pipeline_joint_config.cpp.o")
    for src in "${implant_sources[@]}"; do extra+=("$out/$(echo "$src" | tr '/' '_').o"); done
  fi
  [[ $target == table ]] && extra=("$out/common_csv.cpp.o" "$out/imaging_goniometer.cpp.o" "$out/imaging_triangle.cpp.o")
  [[ $target == recording ]] && extra=("$out/common_csv.cpp.o" "$out/pipeline_recording_io.cpp.o")
  if [[ $target == implant ]]; then
    libs+=(-lyaml-cpp)
    extra=("$out/pipeline_config.cpp.o")
    for src in "${implant_sources[@]}"; do extra+=("$out/$(echo "$src" | tr '/' '_').o"); done
  fi
  if [[ $target == study ]]; then
    libs+=(-lyaml-cpp -lnlopt)
    extra=("$out/pipeline_config.cpp.o")
    for src in "${implant_sources[@]}" "${study_sources[@]}"; do extra+=("$out/$(echo "$src" | tr '/' '_').o"); done
  fi
  throttle
  clang++ "${flags[@]}" -fsanitize=fuzzer "$here/fuzz/fuzz_$target.cpp" "${objects[@]:0:${#common_sources[@]}}" "${extra[@]}" "${libs[@]}" -o "$out/fuzz_$target" &
  pending+=($!)
done
wait_all
# fuzz TARGET: one target's run (its report printed when it is done, see below).
fuzz() {
  local target=$1 scratch=$out/corpus_$1
  mkdir -p "$scratch"
  if ((plateau)); then echo "== fuzz_$target for up to ${seconds}s, stopping after ${plateau}s without new coverage"
  else echo "== fuzz_$target for ${seconds}s"; fi
  # 2 GB RSS and 512 MB per allocation: a header that makes a reader allocate more is a finding.
  run_fuzzer "$target" "$out/fuzz_$target" "$scratch" "$here/fuzz/corpus/$target" -max_total_time="$seconds" -max_len=131072 -timeout=10 \
    -rss_limit_mb=2048 -malloc_limit_mb=512 -artifact_prefix="$here/fuzz/findings/${target}_" -print_final_stats=1
  if has_findings "$target"; then echo "fuzz_$target: findings in fuzz/findings" >&2; exit 1; fi
  if ((merge)); then "$out/fuzz_$target" -merge=1 "$here/fuzz/corpus/$target" "$scratch" >/dev/null 2>&1; fi
}
# The targets `jobs` at a time, each one's report kept until its batch is done and then printed
# in order, so the log reads as if they had run one after another.
status=0
for ((first = 0; first < ${#targets[@]}; first += jobs)); do
  batch=("${targets[@]:first:jobs}")
  pids=()
  for target in "${batch[@]}"; do
    fuzz "$target" > "$out/report_$target.txt" 2>&1 &
    pids+=($!)
  done
  for k in "${!batch[@]}"; do
    rc=0
    wait "${pids[$k]}" || rc=$?
    cat "$out/report_${batch[$k]}.txt"
    ((rc == 0)) || status=1
  done
  ((status == 0)) || exit 1
done

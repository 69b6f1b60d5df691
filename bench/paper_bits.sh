#!/usr/bin/env bash
# Bit-identity check of make paper's experiments (issue 19): runs every experiment of scripts/paper.sh
# for seeds 1..N with this tree's hrl-train (through paper.sh itself, so with the same config
# composition and the same transfers), then compares each run's trials.csv and
# checkpoints/planner.ckpt byte for byte with a reference make paper (default runs/paper of this tree,
# read only). Learner checkpoints are compared too but only reported (issue 19 allows them to differ
# where a subnormal became 0, or in their layout). Minutes of runs: not part of make test.
# Exit 0 when every compared run is the same, 1 when one differs or is missing.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
usage() {
    cat <<'USAGE'
Usage: bench/paper_bits.sh [options]
  -r, --ref DIR     reference make paper folder (default runs/paper of this tree)
  -o, --out DIR     where the runs go (default: a new folder under /tmp, kept)
      --seeds N     seeds 1..N (default 2)
  -j, --jobs N      runs at a time (default 2)
      --only LIST   comma-separated experiments (default: all of paper.sh)
      --bin PATH    hrl-train (default: build/bin/hrl-train)
      --compare     only compare an existing --out folder
  -h, --help        this text
USAGE
}
die() { echo "paper_bits.sh: $*" >&2; exit 2; }
ref=$here/runs/paper out="" seeds=2 jobs=2 only="" bin="$here/build/bin/hrl-train" cmp_only=0
while [ $# -gt 0 ]; do
    case "$1" in
    -r|--ref) ref=${2:?}; shift ;;
    -o|--out) out=${2:?}; shift ;;
    --seeds) seeds=${2:?}; shift ;;
    -j|--jobs) jobs=${2:?}; shift ;;
    --only) only=${2:?}; shift ;;
    --bin) bin=${2:?}; shift ;;
    --compare) cmp_only=1 ;;
    -h|--help) usage; exit 0 ;;
    *) die "unknown argument '$1' (see -h)" ;;
    esac
    shift
done
[ -d "$ref" ] || die "$ref: no reference folder"
[ -n "$out" ] || { [ "$cmp_only" = 0 ] || die "--compare needs --out"; out=$(mktemp -d /tmp/paper_bits.XXXXXX); }
mkdir -p "$out"
if [ "$cmp_only" = 0 ]; then
    args=(-o "$out" -j "$jobs" --seeds "$seeds" --log-seeds none --bin "$bin")
    [ -z "$only" ] || args+=(--only "$only")
    "$here/scripts/paper.sh" "${args[@]}" >"$out/paper.out" 2>&1 || echo "paper_bits.sh: paper.sh failed (see $out/paper.out)" >&2
fi
same=0 diff=0 missing=0 lsame=0
for d in "$out"/*/s*/; do
    [ -f "$d/summary.ini" ] || continue
    rel=${d#"$out"/}; rel=${rel%/}
    case $rel in *.part) continue ;; esac
    r="$ref/$rel"
    if [ ! -f "$r/trials.csv" ]; then echo "no-ref  $rel"; missing=$((missing + 1)); continue; fi
    t=same p=same l=differs
    cmp -s "$d/trials.csv" "$r/trials.csv" || t=DIFF
    cmp -s "$d/checkpoints/planner.ckpt" "$r/checkpoints/planner.ckpt" || p=DIFF
    cmp -s "$d/checkpoints/learner.ckpt" "$r/checkpoints/learner.ckpt" && l=same && lsame=$((lsame + 1))
    if [ "$t" = same ] && [ "$p" = same ]; then same=$((same + 1)); else diff=$((diff + 1)); fi
    printf '%-24s trials %-5s planner %-5s learner %s\n' "$rel" "$t" "$p" "$l"
done
echo "paper_bits.sh: $same runs the same (trials.csv and planner.ckpt), $diff differ, $missing without a reference; learner.ckpt byte-equal in $lsame; runs in $out"
[ "$diff" = 0 ] && [ "$missing" = 0 ] && [ "$same" -gt 0 ]

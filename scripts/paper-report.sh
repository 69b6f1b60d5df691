#!/usr/bin/env bash
# Aggregates the runs of scripts/paper.sh into the report (docs/results.md and docs/results/*.png):
# the paper's numbers beside ours per experiment, the learning-curve plots (gnuplot, from trials.csv),
# hrl-report's stick figures and joint angles from the logged runs, and the paper's findings checked.
set -euo pipefail

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)

usage() {
    cat <<'EOF'
Usage: scripts/paper-report.sh [-i RUNS] [-o REPORT.md] [--png-dir DIR] [--no-logs] [--title T] [--keep FILE] [--gp-dir DIR]
Reads RUNS/<experiment>/s<seed>/ (written by scripts/paper.sh) and writes REPORT.md with a table
per experiment (runs reaching 10 successes, trials to the 10th success, simulated minutes,
sub-goals per stand-up: ours beside the paper's), the paper's qualitative findings checked
against the data (PASS / FAIL / UNDECIDED), wall times, and PNG plots into DIR. Only finished
runs (summary.ini) count; unfinished ones are listed.
Options:
  -i, --runs DIR      the runs (default: runs/paper)
  -o, --out FILE      the report (default: docs/results.md)
      --png-dir DIR   plots (default: results/ beside the report)
      --no-logs       do not run hrl-report on the logged runs (no stick-figure/joint plots)
      --title T       first heading (default: "Results beside the paper's")
      --keep FILE     append FILE as "Earlier measurements" (earlier results kept, not re-run)
      --gp-dir DIR    keep the gnuplot scripts and their data there (to redraw a plot)
  -h, --help          this text
EOF
}
die() { echo "paper-report.sh: $*" >&2; exit 1; }

RUNS="$ROOT/runs/paper" OUT="$ROOT/docs/results.md" PNG="" LOGS=1 TITLE="Results beside the paper's" KEEP="" GPDIR=""
while [ $# -gt 0 ]; do
    case "$1" in
    -i|--runs) RUNS=${2:?-i needs a folder}; shift ;;
    -o|--out) OUT=${2:?-o needs a file}; shift ;;
    --png-dir) PNG=${2:?--png-dir needs a folder}; shift ;;
    --no-logs) LOGS=0 ;;
    --title) TITLE=${2:?--title needs a text}; shift ;;
    --keep) KEEP=${2:?--keep needs a file}; shift ;;
    --gp-dir) GPDIR=${2:?--gp-dir needs a folder}; shift ;;
    -h|--help) usage; exit 0 ;;
    *) die "unknown argument '$1' (see -h)" ;;
    esac
    shift
done
[ -z "$KEEP" ] || [ -f "$KEEP" ] || die "--keep $KEEP: no such file"
[ -d "$RUNS" ] || die "$RUNS: no such folder (run scripts/paper.sh first)"
command -v gnuplot >/dev/null || die "gnuplot not installed (scripts/install-deps.sh)"
[ -n "$PNG" ] || PNG="$(dirname "$OUT")/results"
mkdir -p "$PNG" "$(dirname "$OUT")"
PNG=$(cd "$PNG" && pwd)
PNGREL=$(realpath --relative-to="$(dirname "$(realpath -m "$OUT")")" "$PNG")
REPORT_T0=$(date +%s.%N)
if [ -n "$GPDIR" ]; then
    mkdir -p "$GPDIR"; TMP=$(cd "$GPDIR" && pwd)
else
    TMP=$(mktemp -d); trap 'rm -rf "$TMP"' EXIT
fi

# name | title | paper: runs ok | runs | trials to 10th | simulated min | sub-goals
PAPER="
3.1-two-joint|3.1 two-joint robot, hierarchical|7|10|749|30|4.3
3.1-free|3.1 two-joint robot, the paper's free choice of sub-goals, sigma2 and reach|7|10|749|30|4.3
3.1-paper|3.1 two-joint robot, the paper's printed learning parameters|7|10|749|30|4.3
3.1-faithful|3.1 two-joint robot, every printed value with the white-noise reading of sigma, moves = forward|7|10|749|30|4.3
3.1-trace-norm|3.1 two-joint robot, ours with the actor trace and the normalised modulation (docs/learning-speed.md)|7|10|749|30|4.3
3.2-d25|3.2 one-joint robot, dtheta1 = 25 deg|9|10|408|19|6.3
3.2-d30|3.2 one-joint robot, dtheta1 = 30 deg|10|10|375|16|4.5
3.2-d50|3.2 one-joint robot, dtheta1 = 50 deg|2|10|463|16|4
3.2-d25-free|3.2 one-joint robot, dtheta1 = 25 deg, the paper's free choice of sub-goals|9|10|408|19|6.3
3.2-d30-free|3.2 one-joint robot, dtheta1 = 30 deg, the paper's free choice of sub-goals|10|10|375|16|4.5
3.2-d50-free|3.2 one-joint robot, dtheta1 = 50 deg, the paper's free choice of sub-goals|2|10|463|16|4
3.3-plain|3.3 plain actor-critic, one-joint robot|5|10|1685|56|-
3.4-no-rsub|3.4 one-joint hierarchical without Rsub, sigma = 0.3|0|10|-|-|-
4-transfer|4 transfer: from the successful 3.1 runs onto the hardware model|6|7|164|-|-
4-scratch|4 from scratch on the hardware model (not in the paper)|-|-|-|-|-
"

ini_get() { awk -F' *= *' -v k="$2" '$1 == k { print $2; exit }' "$1" 2>/dev/null || true; }
# a key of a given section of a run's config.ini
cfg_get() { awk -F' *= *' -v s="[$2]" -v k="$3" '/^\[/ { in_s = ($0 == s) } in_s && $1 == k { print $2; exit }' "$1"; }

# One line per finished run, from its trials.csv (rows are this run's trials, so a transferred run
# counts from its own start): seed trials successes t10 sim_to_t10_s sim_all_s subgoals_per_success
# wall_s summary_trials
# A against B as a word (more / fewer / same; "-" when either is missing); a number to 1 decimal
cmpw() { awk -v a="$1" -v b="$2" 'BEGIN { if (b == "-" || a == "-") print "-"; else if (a + 0 > b + 0) print "more"; else if (a + 0 < b + 0) print "fewer"; else print "same" }'; }
r1() { [ "$1" = - ] && echo - || printf '%.1f' "$1"; }
run_stats() {
    local d=$1 seed=${1##*/s}
    awk -F, -v seed="$seed" -v wall="$(ini_get "$d/summary.ini" wall_s)" -v st="$(ini_get "$d/summary.ini" trials)" '
        NR > 1 { n++; sim += $3; if ($2 == "success") { s++; sg += $5; if (s == 10) { t10 = n; sim10 = sim } } }
        END { printf "%s %d %d %s %s %.3f %s %s %s\n", seed, n, s, t10 ? t10 : "-", t10 ? sprintf("%.3f", sim10) : "-",
                     sim, s ? sprintf("%.2f", sg / s) : "-", wall == "" ? "-" : wall, st == "" ? "-" : st }' "$d/trials.csv"
}

# mean, sample spread and range of the numeric first column ("-" ignored): "mean sd min max n"
# Numbers as numbers, never "2.5e+02": num(x, k) rounds to k significant digits and prints them in
# fixed notation without trailing zeros (251.3 -> "251.3", 246 with k = 2 -> "250", 93.2 -> "93.2",
# 0.01234 with k = 2 -> "0.012"). Means get 4 digits, spreads 2, the range 4 or, when whole (trial
# counts), all of its digits.
AWK_NUM='function num(x, k,   a, e, d, r, t) {
    if (x == 0) return "0"
    a = x < 0 ? -x : x; e = int(log(a) / log(10)); if (10 ^ e > a) e--; if (10 ^ (e + 1) <= a) e++
    d = k - 1 - e; if (d < 0) { r = 10 ^ (-d); return sprintf("%d", int(x / r + (x < 0 ? -0.5 : 0.5)) * r) }
    t = sprintf("%." d "f", x); if (t ~ /\./) { sub(/0+$/, "", t); sub(/\.$/, "", t) }; return t }
function numr(x) { return x == int(x) ? sprintf("%d", x) : num(x, 4) }'
stats() { awk "$AWK_NUM"'
    $1 != "-" { x[n++] = $1; s += $1 } END {
    if (!n) { print "- - - - 0"; exit }
    m = s / n; v = 0; lo = hi = x[0]
    for (i = 0; i < n; i++) { v += (x[i] - m) ^ 2; if (x[i] < lo) lo = x[i]; if (x[i] > hi) hi = x[i] }
    printf "%s %s %s %s %d\n", num(m, 4), num((n > 1) ? sqrt(v / (n - 1)) : 0, 2), numr(lo), numr(hi), n }'; }

{
echo "# $TITLE"
echo
echo "Generated by \`scripts/paper-report.sh\` from the runs in \`$(realpath --relative-to="$ROOT" "$RUNS" 2>/dev/null || echo "$RUNS")\`"
echo "($(date -u '+%F %H:%M UTC'), commit $(git -C "$ROOT" rev-parse --short HEAD 2>/dev/null || echo '?')). Every number marked"
echo "\"ours\" is measured by these runs; the paper's are Morimoto and Doya (2001) as printed."
echo "Measures, as the paper's: a run *succeeds* when it reaches 10 successful stand-ups within its"
echo "trial limit (where it stops); *trials to the 10th success* and *simulated minutes* (the trials'"
echo "simulated time up to then) are averaged over the successful runs, mean +- sample spread"
echo "[min-max]; *sub-goals per stand-up* is the sub-goals reached in the successful trials."
echo "Configurations: \`config/experiments/\`, what each changes and why: \`docs/experiments.md\`."
echo
} >"$TMP/head.md"

: >"$TMP/body.md" ; : >"$TMP/summary.tsv" ; : >"$TMP/bar.md" ; : >"$TMP/other.md"
allwall=0
# hrl-report on the first logged run of each experiment, all at once (one process per core): the
# loop below only reads what they left ($d/report.rc)
if [ "$LOGS" = 1 ]; then
    while IFS='|' read -r name _; do
        [ -n "$name" ] && [ -d "$RUNS/$name" ] || continue
        for d in "$RUNS/$name"/s*; do
            [[ "$d" == *.part ]] && continue
            [ -f "$d/log.lcm" ] && [ -f "$d/summary.ini" ] || continue
            printf '%s\0' "$d"
            break
        done
    done <<<"$PAPER" | xargs -0 -r -P "$(nproc 2>/dev/null || echo 2)" -I{} sh -c \
        '"$1" -i "$2/log.lcm" -o "$2/report" >"$2/report.log" 2>&1; echo $? >"$2/report.rc"' sh "$ROOT/build/bin/hrl-report" {}
fi
while IFS='|' read -r name title p_ok p_n p_t10 p_min p_sg; do
    [ -n "$name" ] || continue
    dir="$RUNS/$name"
    [ -d "$dir" ] || continue
    : >"$TMP/$name.runs"
    for d in "$dir"/s*; do
        [[ "$d" == *.part ]] && continue
        [ -f "$d/summary.ini" ] && [ -f "$d/trials.csv" ] || continue
        run_stats "$d" >>"$TMP/$name.runs"
    done
    sort -n -o "$TMP/$name.runs" "$TMP/$name.runs"
    unfinished=$(find "$dir" -maxdepth 1 -name 's*.part' -printf '%f ' | sed 's/\.part//g')
    nruns=$(grep -c . "$TMP/$name.runs" || true)
    {
    echo "## $title"
    echo
    if [ -f "$dir/SKIPPED" ]; then echo "**Skipped:** $(cat "$dir/SKIPPED")."; echo; fi
    if [ "$nruns" = 0 ]; then
        echo "No finished run.${unfinished:+ Unfinished: $unfinished.}"
        echo
        echo "$name 0 0 - - - - - -" >>"$TMP/summary.tsv"
        continue
    fi
    cfgfile=$(ls "$dir"/s*/config.ini | grep -v '\.part/' | head -n 1)
    limit=$(cfg_get "$cfgfile" run max_trials)
    ok=$(awk '$4 != "-"' "$TMP/$name.runs" | wc -l)
    total_s=$(awk '{ s += $3 } END { print s + 0 }' "$TMP/$name.runs")
    read -r t_m t_sd t_lo t_hi _ < <(awk '{ print $4 }' "$TMP/$name.runs" | stats)
    read -r m_m m_sd m_lo m_hi _ < <(awk '$5 != "-" { print $5 / 60 } $5 == "-" { print "-" }' "$TMP/$name.runs" | stats)
    read -r a_m a_sd a_lo a_hi _ < <(awk '{ print $6 / 60 }' "$TMP/$name.runs" | stats)
    read -r g_m g_sd _ _ g_n < <(awk '$4 != "-" { print $7 }' "$TMP/$name.runs" | stats)
    read -r w_sum < <(awk '$8 != "-" { s += $8 } END { printf "%.1f\n", s }' "$TMP/$name.runs")
    allwall=$(awk -v a="$allwall" -v b="$w_sum" 'BEGIN { print a + b }')
    fmt() { [ "$1" = - ] && echo "-" || echo "$1 +- $2 [$3-$4]"; }
    echo "Finished runs: $nruns (seeds $(awk '{ printf "%s%s", (NR > 1) ? "," : "", $1 }' "$TMP/$name.runs")), up to $limit trials each.${unfinished:+ Unfinished (not counted): $unfinished.}"
    bins=$( (cat "$dir"/s*/BINARY 2>/dev/null || true) | sort | uniq -c | awk '{ printf "%s%s (%d runs)", (NR > 1) ? ", " : "", $2, $1 }')
    unrec=0
    for d in "$dir"/s*; do [[ "$d" == *.part ]] || [ ! -f "$d/summary.ini" ] || [ -f "$d/BINARY" ] || unrec=$((unrec + 1)); done
    [ "$unrec" = 0 ] || bins="${bins:+$bins, }not recorded ($unrec runs)"
    echo "hrl-train (sha256 prefix): $bins."
    if ls "$dir"/s*/RESUMED_WITH_CHECKPOINT_PARAMS >/dev/null 2>&1; then
        echo
        echo "**Caveat:** these runs were started with \`hrl-train --resume\` (with \`--new-run\` where it"
        echo "exists), which restores the checkpoint's learning parameters with the learned state: the paper's"
        echo "hardware parameters (alpha 0.05, sigma 0.3/0.05, m1 0, m2 150) did **not** take effect. Trials are"
        echo "counted from the transfer's start. Needs hrl-train to take the parameters from the config."
    fi
    echo
    echo "| measure | paper | ours |"
    echo "| --- | --- | --- |"
    echo "| runs reaching 10 successes | $p_ok/$p_n | $ok/$nruns |"
    echo "| successful stand-ups, all trials of all runs | | $total_s |"
    echo "| trials to the 10th success | $p_t10 | $(fmt "$t_m" "$t_sd" "$t_lo" "$t_hi") |"
    echo "| simulated minutes to the 10th success | $p_min | $(fmt "$m_m" "$m_sd" "$m_lo" "$m_hi") |"
    echo "| simulated minutes per run (all its trials) | | $(fmt "$a_m" "$a_sd" "$a_lo" "$a_hi") |"
    echo "| sub-goals per successful stand-up | $p_sg | $( [ "$g_n" = 0 ] && echo - || echo "$g_m" ) |"
    echo "| wall time, sum over runs (s) | | $w_sum |"
    echo
    echo "Per run (trials, successes, trial of the 10th success, simulated minutes, sub-goals per success):"
    echo
    echo "| seed | trials | successes | 10th at | sim min | sub-goals | wall s |"
    echo "| --- | --- | --- | --- | --- | --- | --- |"
    awk '{ printf "| %s | %s | %s | %s | %.1f | %s | %s |\n", $1, $2, $3, $4, $6 / 60, $7, $8 }' "$TMP/$name.runs"
    echo
    } >>"$TMP/body.md"
    # the bar: at least the paper's success rate, no more trials than the paper
    if [ "$p_ok" != - ]; then
        verdict=$(awk -v ok="$ok" -v n="$nruns" -v pok="$p_ok" -v pn="$p_n" -v t="$t_m" -v pt="$p_t10" 'BEGIN {
            rate = ok / n; prate = pok / pn
            if (pok == 0) { print "n/a (the paper reports a failure here)"; exit }
            if (rate < prate) { print "MISSED (success rate)"; exit }
            if (pt != "-" && t != "-" && t + 0 > pt + 0) { print "MISSED (trials)"; exit }
            print "MET" }')
        echo "| $title | $p_ok/$p_n, $p_t10 trials | $ok/$nruns, $( [ "$t_m" = - ] && echo - || echo "$t_m" ) trials | $verdict |" >>"$TMP/bar.md"
    fi
    echo "$name $nruns $ok $t_m $total_s" >>"$TMP/summary.tsv"
    # the measures beyond the bar: simulated minutes and sub-goals, where the paper gives them
    if [ "$p_min" != - ] && [ "$ok" != 0 ]; then
        g_o=$( [ "$p_sg" = - ] && echo - || r1 "$g_m" )
        echo "| $name | $p_min | $(r1 "$m_m") | $(cmpw "$m_m" "$p_min") | $p_sg | $g_o | $(cmpw "$g_o" "$p_sg") |" >>"$TMP/other.md"
    fi

    # plots: performance index per trial (a) and sub-goals per block of 50 trials (b), per seed
    : >"$TMP/$name.perf"; : >"$TMP/$name.blocks"; : >"$TMP/$name.t10"; seeds=""
    mapfile -t seed_dirs < <(printf '%s\n' "$dir"/s* | sort -V) # s1 s2 ... s10, the key in order
    for d in "${seed_dirs[@]}"; do
        [[ "$d" == *.part ]] && continue
        [ -f "$d/summary.ini" ] || continue
        seeds="$seeds ${d##*/s}"
        awk -F, 'NR > 1 { n++; print n, $4 }' "$d/trials.csv" >>"$TMP/$name.perf"
        printf '\n\n' >>"$TMP/$name.perf"
        awk -F, 'NR > 1 { n++; b = int((n - 1) / 50); s[b] += $5; c[b]++ }
                 END { for (i = 0; i in c; i++) print i * 50 + 25, s[i] / c[i] }' "$d/trials.csv" >>"$TMP/$name.blocks"
        printf '\n\n' >>"$TMP/$name.blocks"
        awk -F, 'NR > 1 { n++; if ($2 == "success" && ++s == 10) print n, $4 }' "$d/trials.csv" >>"$TMP/$name.t10"
    done
    [ -s "$TMP/$name.t10" ] || echo "NaN NaN" >"$TMP/$name.t10"
    # (b)'s ranges given, never autoscaled: a smoke run's few trials (one block, the same mean)
    # would make gnuplot warn of an empty range
    b_range=$(awk 'NF == 2 { if ($1 > x) x = $1; if ($2 > y) y = $2 } END { printf "[0:%g] [0:%g]", x + 25, (y > 1 ? y : 1) * 1.1 }' "$TMP/$name.blocks")
    # one colour per seed, the same in both panels, named in the key beside them
    cat >"$TMP/$name.gp" <<EOF
set terminal pngcairo size 1000,640 font ",10"
set output "$PNG/$name.png"
seeds = "${seeds# }"
set multiplot layout 2,1 title "$title: $nruns runs"
set xlabel "trial"; set ylabel "performance index (m s)"; set grid
set key outside right top vertical title "seed" box
set title "(a) integral of the head height per trial; circles: 10th success"
plot for [i=0:$((nruns - 1))] "$TMP/$name.perf" index i with lines lw 0.6 lc i + 1 title word(seeds, i + 1), \\
     "$TMP/$name.t10" with points pt 6 ps 2 lc rgb "black" title "10th"
set xrange ${b_range% *}; set yrange ${b_range#* }; set ylabel "sub-goals reached"; set title "(b) mean sub-goals reached per block of 50 trials"
plot for [i=0:$((nruns - 1))] "$TMP/$name.blocks" index i with linespoints pt 7 ps 0.5 lc i + 1 title word(seeds, i + 1)
unset multiplot
EOF
    gnuplot "$TMP/$name.gp" || die "gnuplot failed on $name"
    echo "![$name]($PNGREL/$name.png)" >>"$TMP/body.md"
    echo >>"$TMP/body.md"
    # which postures were reached (the lead's table of Section 3.1, now for every hierarchical run)
    if [ "$(cfg_get "$cfgfile" run variant)" != plain ]; then
        mstep=$(cfg_get "$cfgfile" upper theta_m_step); mmin=$(cfg_get "$cfgfile" upper theta_m_min)
        mmax=$(cfg_get "$cfgfile" upper theta_m_max)
        {
        echo "Sub-goals reached over all trials, by the sub-goal's theta_m (deg):"
        echo
        awk -v lo="$mmin" -v hi="$mmax" -v st="$mstep" 'BEGIN { n = int((hi - lo) / st + 0.5) + 1
            printf "| seed |"; for (i = n - 1; i >= 0; i--) printf " %g |", lo + i * st; printf "\n| --- |"
            for (i = 0; i < n; i++) printf " --- |"; printf "\n" }'
        for d in "$dir"/s*; do
            [[ "$d" == *.part ]] && continue
            [ -f "$d/summary.ini" ] || continue
            awk -F, -v seed="${d##*/s}" -v lo="$mmin" -v hi="$mmax" -v st="$mstep" '
                BEGIN { n = int((hi - lo) / st + 0.5) + 1 }
                NR > 1 { k = split($7, c, " "); for (j = 1; j <= $5 && j <= k; j++) h[c[j] % n]++ }
                END { printf "| %s |", seed; for (i = n - 1; i >= 0; i--) printf " %d |", h[i]; printf "\n" }' "$d/trials.csv"
        done | sort -t'|' -k2n
        echo
        } >>"$TMP/body.md"
    fi
    # stick figures and joint angles of a logged run (hrl-report picks the last success, else the last trial)
    if [ "$LOGS" = 1 ]; then
        for d in "$dir"/s*; do
            [[ "$d" == *.part ]] && continue
            [ -f "$d/log.lcm" ] && [ -f "$d/summary.ini" ] || continue
            if [ "$(cat "$d/report.rc" 2>/dev/null)" = 0 ]; then
                s=${d##*/s}
                cp "$d/report/standup.png" "$PNG/$name-s$s-standup.png"
                cp "$d/report/joints.png" "$PNG/$name-s$s-joints.png"
                chosen=$(sed -n 's/^chosen trial: //p' "$d/report/summary.txt")
                # the last successful stand-up, animated at real speed (hrl-report's standup_last.gif)
                anim=$(sed -n 's/^animation standup_last.gif: \(trial [0-9]*, [0-9.]* s\),.*/\1/p' "$d/report/summary.txt")
                rm -f "$PNG/$name-s$s-standup.gif"
                [ -z "$anim" ] || cp "$d/report/standup_last.gif" "$PNG/$name-s$s-standup.gif"
                {
                echo "Seed $s, from its log, trial ${chosen:-?} (hrl-report): stick figures with the"
                echo "sub-goal postures (as Fig. 5) and joint angles with the sub-goal switches (as Fig. 14)."
                [ -z "$anim" ] || echo "Under the strip, the run's last successful stand-up ($anim) at real speed, its sub-goal in blue."
                echo
                echo "![$name seed $s stand-up]($PNGREL/$name-s$s-standup.png)"
                [ -z "$anim" ] || echo "![$name seed $s stand-up, animated]($PNGREL/$name-s$s-standup.gif)"
                echo "![$name seed $s joints]($PNGREL/$name-s$s-joints.png)"
                echo
                } >>"$TMP/body.md"
            else
                echo "hrl-report failed on $d/log.lcm (see $d/report.log)." >>"$TMP/body.md"; echo >>"$TMP/body.md"
            fi
            break
        done
    fi
done <<<"$PAPER"

# Fig. 8: the sub-goal sequences in joint-angle space for each dtheta1 (the last successful trial of
# each run, else its last trial, which is said)
fig8=0; : >"$TMP/fig8.gp"
{
echo "set terminal pngcairo size 1500,460 font \",10\""
echo "set output \"$PNG/fig8-subgoals.png\""
echo "set multiplot layout 1,3 title \"Sub-goal sequences in (theta1, theta_m), one line per run\""
echo "set xlabel \"theta1 (deg)\"; set ylabel \"theta_m (deg)\"; set xrange [-160:10]; set yrange [-5:95]; set grid; set key off"
} >"$TMP/fig8.gp"
for w in 25 30 50; do
    dir="$RUNS/3.2-d$w"; : >"$TMP/fig8-$w.dat"; nsucc=0; nall=0; fseeds=""
    mapfile -t seed_dirs < <(printf '%s\n' "$dir"/s* | sort -V)
    for d in "${seed_dirs[@]}"; do
        [[ "$d" == *.part ]] && continue
        [ -f "$d/summary.ini" ] || continue
        c=$d/config.ini
        awk -F, -v mlo="$(cfg_get "$c" upper theta_m_min)" -v mst="$(cfg_get "$c" upper theta_m_step)" \
            -v mhi="$(cfg_get "$c" upper theta_m_max)" -v tlo="$(cfg_get "$c" upper theta1_min)" \
            -v tst="$(cfg_get "$c" upper theta1_step)" '
            NR > 1 { last = $7; if ($2 == "success") { succ = $7; any = 1 } }
            END { n = int((mhi - mlo) / mst + 0.5) + 1; s = any ? succ : last
                  print 0 + 0, 90   # the start posture (theta1 0, theta_m 90)
                  k = split(s, c, " "); for (j = 1; j <= k; j++) print tlo + int(c[j] / n) * tst, mlo + (c[j] % n) * mst
                  printf "\n\n"; exit !any }' "$d/trials.csv" >>"$TMP/fig8-$w.dat" && nsucc=$((nsucc + 1)) || true
        nall=$((nall + 1)); fig8=1; fseeds="$fseeds ${d##*/s}"
    done
    n=$(grep -c '^$' "$TMP/fig8-$w.dat" || true); n=$((n / 2))
    echo "set title \"dtheta1 = $w deg: $nsucc of $nall runs with a success\"" >>"$TMP/fig8.gp"
    if [ "$n" -gt 0 ]; then
        echo "seeds = \"${fseeds# }\"; set key outside right top title \"seed\" box" >>"$TMP/fig8.gp"
        echo "plot for [i=0:$((n - 1))] \"$TMP/fig8-$w.dat\" index i with linespoints pt 7 title word(seeds, i + 1)" >>"$TMP/fig8.gp"
    else
        echo "set key off; plot NaN" >>"$TMP/fig8.gp"
    fi
done
echo "unset multiplot" >>"$TMP/fig8.gp"
if [ "$fig8" = 1 ]; then
    gnuplot "$TMP/fig8.gp" || die "gnuplot failed on Fig. 8"
    { echo "## Sub-goals in joint-angle space for each dtheta1 (as Fig. 8)"; echo
      echo "Each run's last successful trial (else its last trial, as the panel title says), from the"
      echo "start posture through its sub-goal cells, in (theta1, theta_m)."; echo
      echo "![sub-goals per dtheta1]($PNGREL/fig8-subgoals.png)"; echo; } >>"$TMP/body.md"
fi

# the paper's qualitative findings, tested on the data
get() { awk -v n="$1" -v f="$2" '$1 == n { print $f; found = 1 } END { if (!found) print "" }' "$TMP/summary.tsv"; }
# compare A B: PASS if A is better than B (more runs succeeding, or as many and fewer trials to the
# 10th success), UNDECIDED if a side has no finished run or neither succeeded at all, else FAIL
better() {
    local na ka ta nb kb tb
    na=$(get "$1" 2); ka=$(get "$1" 3); ta=$(get "$1" 4)
    nb=$(get "$2" 2); kb=$(get "$2" 3); tb=$(get "$2" 4)
    awk -v na="${na:-0}" -v ka="${ka:-0}" -v ta="${ta:--}" -v nb="${nb:-0}" -v kb="${kb:-0}" -v tb="${tb:--}" 'BEGIN {
        if (na == 0 || nb == 0) { print "UNDECIDED (no finished runs)"; exit }
        if (ka == 0 && kb == 0) { print "UNDECIDED (no run succeeded on either side)"; exit }
        ra = ka / na; rb = kb / nb
        if (ra > rb) { print "PASS"; exit }
        if (ra == rb && ta != "-" && tb != "-" && ta + 0 < tb + 0) { print "PASS"; exit }
        print "FAIL" }'
}
side() { echo "$(get "$1" 3)/$(get "$1" 2) runs, $(get "$1" 4) trials"; }
{
echo "## The paper's findings, tested"
echo
echo "A is better than B when more of its runs reach 10 successes, or as many and with fewer trials"
echo "to the 10th success (means). UNDECIDED when a side has no finished run or no run succeeded on"
echo "either side: nothing can be concluded from zero against zero."
echo
echo "| finding | A | B | result |"
echo "| --- | --- | --- | --- |"
for h in 3.2-d25 3.2-d30 3.2-d25-free 3.2-d30-free; do
    echo "| hierarchical ($h) beats plain (3.3) | $(side $h) | $(side 3.3-plain) | $(better $h 3.3-plain) |"
done
echo "| Rsub matters: with (3.2-d30) beats without (3.4) | $(side 3.2-d30) | $(side 3.4-no-rsub) | $(better 3.2-d30 3.4-no-rsub) |"
for h in 3.2-d25 3.2-d30; do
    echo "| dtheta1 = 50 is worse: $h beats 3.2-d50 | $(side $h) | $(side 3.2-d50) | $(better $h 3.2-d50) |"
done
for h in 3.2-d25-free 3.2-d30-free; do
    echo "| dtheta1 = 50 is worse: $h beats 3.2-d50-free | $(side $h) | $(side 3.2-d50-free) | $(better $h 3.2-d50-free) |"
done
echo "| transfer helps: 4-transfer beats 4-scratch | $(side 4-transfer) | $(side 4-scratch) | $(better 4-transfer 4-scratch) |"
echo
echo "## The bar (issue 6): at least the paper's success rate, no more trials"
echo
echo "| experiment | paper | ours | verdict |"
echo "| --- | --- | --- | --- |"
cat "$TMP/bar.md"
echo
echo "## Discussion"
echo
alls=$(awk '{ s += $5 } END { print s + 0 }' "$TMP/summary.tsv")
if [ "$alls" = 0 ]; then
    echo "No run of any experiment made a single successful stand-up, so every experiment misses the"
    echo "paper's success rate (3.4 aside, where the paper has none either) and none of its findings"
    echo "can be tested yet (UNDECIDED above): the learning"
    echo "does not work (why: docs/notebook/standup.md, docs/notebook/investigation-standup.md). The tables still show what"
    echo "the runs reached (the sub-goals by theta_m), which is where the learning stops."
else
    echo "Where ours meets or misses the paper, experiment by experiment: the bar table above;"
    echo "the findings table says which of the paper's conclusions the data supports."
    if [ -s "$TMP/other.md" ]; then
        echo
        echo "The bar counts runs and trials. On the paper's two other measures (means over the runs that"
        echo "reached 10; the paper's are single figures), ours:"
        echo
        echo "| experiment | sim min, paper | ours | | sub-goals per stand-up, paper | ours | |"
        echo "| --- | --- | --- | --- | --- | --- | --- |"
        cat "$TMP/other.md"
        echo
        echo "More sub-goals per stand-up means a longer chain of smaller steps: on this model the one-joint"
        echo "robot folds into a deep pike on the lying row and unfolds one grid step at a time"
        echo "(docs/notebook/standup.md sections 7 and 8); more simulated minutes follow from the longer chains and"
        echo "from the runs' failed trials before the 10th success. The plain learner (3.3) needs fewer"
        echo "trials than the paper's but more minutes: the paper's 56 min over 1685 trials are 2.0 s a"
        echo "trial, and most of our plain trials run to the 6 s time limit instead of falling early."
    fi
fi
echo
echo "The robot model is ours where the paper is silent, and it decides whether the stand-up can be"
echo "learnt at all: the robot lies face down (\`hip_sign = -1\`) on a foot 0.20 m long centred at the"
echo "ankle and starts from its rest state there (docs/notebook/standup.md: with a 0.03 m heel the pike it stands"
echo "up through cannot unfold). Learning parameters: 3.1-two-joint uses alpha_a = alpha_c = 0.1,"
echo "sigma1 = 1.0 and sigma2 = 0.2 (paper 0.02, 0.5 and 0.1), a sub-goal reached within 15 deg (paper 10)"
echo "and \`[upper] moves = forward\` (theta_m falls a step at every choice, level moves only on the"
echo "theta_m = 0 row; the paper lets the upper level choose any neighbour); 3.1-free is the same without"
echo "the last three, 3.1-paper keeps every printed"
echo "value. The one-joint experiments (3.2, 3.4) use alpha 0.1 and 3.1's 15 deg reach test,"
echo "\`[upper] moves = no_backward\` (never a sub-goal back toward lying; level moves allowed, their"
echo "stand-up folds along the lying row first) and \`beta_max = 15\` (beta = min(0.2 M(T), 15): the choice"
echo "never becomes fully greedy, so a chain that ends in a dead end is still left now and then) from"
echo "config/experiments/ours.ini; 3.2-d25-free, -d30-free and -d50-free keep the alpha and the reach"
echo "and undo the other two (the paper's choice of sub-goals, config/experiments/free-choice.ini). Why"
echo "each: docs/notebook/standup.md."
echo
echo "Deviations from the paper as printed, always in force (docs/learning.md): \`[upper] no_revisit = true\`"
echo "(the upper level never chooses a cell it has visited in the trial: with the paper's free choice it"
echo "learns to shuttle between two reachable lying postures); reward (22) with cos(theta_m) instead of"
echo "the printed sin(theta_m), which would reward lying; learning rates per 10 ms step. Section 4's"
echo "\"real robot\" is a model (docs/experiments.md), so 4-transfer measures transfer to a perturbed"
echo "simulation, not to hardware."
echo
echo "## Wall time"
echo
if [ -f "$RUNS/wall.log" ]; then
    echo "Each invocation of scripts/paper.sh (a phase; resumed invocations add lines):"
    echo
    echo '```'
    cat "$RUNS/wall.log"
    echo '```'
    echo
    awk '{ for (i = 1; i <= NF; i++) if ($i ~ /^wall_s=/) s += substr($i, 8) } END {
        printf "Total of the invocations: %.0f s (%.1f min). ", s, s / 60 }' "$RUNS/wall.log"
    # the last whole invocation (its "total" line: both phases, transfers included)
    awk '$2 == "total" { for (i = 1; i <= NF; i++) if ($i ~ /^total_s=/) t = substr($i, 9); j = $0 }
         END { if (t != "") printf "The last paper.sh invocation in all: %.0f s (%.1f min) (%s). ", t, t / 60, j }' "$RUNS/wall.log"
fi
echo "Sum of the runs' own wall times: $allwall s (one core each). This report: $(awk -v a="$REPORT_T0" -v b="$(date +%s.%N)" 'BEGIN { printf "%.1f", b - a }') s."
echo
} >"$TMP/tail.md"

if [ -n "$KEEP" ]; then
    { echo "## Earlier measurements (kept, not re-run by make paper)"; echo; cat "$KEEP"; echo; } >>"$TMP/tail.md"
fi
cat "$TMP/head.md" "$TMP/body.md" "$TMP/tail.md" >"$OUT"
echo "paper-report.sh: wrote $OUT and $(ls "$PNG"/*.png 2>/dev/null | wc -l) plots in $PNG"

#!/usr/bin/env bash
# scripts/paper-report.sh on runs written here with known numbers (three seeds of 3.2-d30 whose
# 10th success comes at trials 119, 934 and 300): the table prints the mean, the spread and the
# range as plain numbers (451 +- 430 [119-934], never "4.3e+02"), every number in the report's
# "+-" cells is a plain number, and each panel's key names the seeds (--gp-dir keeps the gnuplot
# scripts to look at).
source "$(dirname "$0")/tools_lib.sh"
RUNS="$T/runs"
mkrun() { # SEED T10: trials 1..T10, the last 10 of them successes, 1 s each
  local d="$RUNS/3.2-d30/s$1"
  mkdir -p "$d"
  awk -v t10="$2" 'BEGIN { print "trial,result,duration_s,perf_index_ms,n_subgoals,successes,cells"
    for (i = 1; i <= t10; i++) { ok = i > t10 - 10; s += ok
      printf "%d,%s,1.0,%s,%d,%d,%s\n", i, ok ? "success" : "fall", ok ? 5.5 : 0.25, ok ? 3 : 1, s, ok ? "4 3 0" : "4" } }' >"$d/trials.csv"
  printf '[summary]\ntrials = %s\nwall_s = 2.5\n' "$2" >"$d/summary.ini"
  printf '[run]\nvariant = one_joint\nmax_trials = 1000\n[upper]\ntheta_m_min = 0\ntheta_m_max = 90\ntheta_m_step = 30\ntheta1_min = -150\ntheta1_step = 30\n' >"$d/config.ini"
}
mkrun 1 119; mkrun 2 934; mkrun 3 300
# seed 1 has a log (a demo log: trials 2 and 4 stand up): its stand-up is drawn and animated
"$B/hrl-report" --demo-log "$RUNS/3.2-d30/s1/log.lcm" --demo-trials 4 --demo-seconds 1 >/dev/null
check "paper-report.sh writes the report" \
  scripts/paper-report.sh -i "$RUNS" -o "$T/report.md" --gp-dir "$T/gp"
check "the logged seed's last stand-up is animated beside its strip" \
  bash -c "grep -q '^!\[3.2-d30 seed 1 stand-up, animated\](results/3.2-d30-s1-standup.gif)\$' '$T/report.md' &&
    [ \"\$(head -c 6 '$T/results/3.2-d30-s1-standup.gif')\" = GIF89a ] && grep -q 'last successful stand-up (trial 4, 1.000 s)' '$T/report.md'"
row=$(grep '^| trials to the 10th success |' "$T/report.md" || true)
check "trials to the 10th success: 451 +- 430 [119-934] ($row)" \
  [ "$row" = "| trials to the 10th success | 375 | 451 +- 430 [119-934] |" ]
plain_numbers() { # every "A +- B [C-D]" cell: plain decimal numbers
  local bad
  bad=$(grep '^|' "$T/report.md" | grep -o '[^|]* +- [^|]*' | grep -Ev '^ *[0-9.]+ \+- [0-9.]+ \[[0-9.]+-[0-9.]+\] *$' || true)
  [ -z "$bad" ] || { echo "  not plain: $bad"; return 1; }
  ! grep -q '[0-9]e[+-][0-9]' "$T/report.md" || { grep '[0-9]e[+-][0-9]' "$T/report.md"; return 1; }
}
check "no number in the report is printed as 1e+02" plain_numbers
check "the panel's gnuplot script names the seeds in its key" \
  bash -c "grep -q '^seeds = \"1 2 3\"' '$T/gp/3.2-d30.gp' && [ \$(grep -c 'title word(seeds, i + 1)' '$T/gp/3.2-d30.gp') = 2 ]"
check "Fig. 8's panel names the seeds in its key" \
  bash -c "grep -q '^seeds = \"1 2 3\"; set key' '$T/gp/fig8.gp' && grep -q 'fig8-30.dat.* title word(seeds, i + 1)' '$T/gp/fig8.gp'"
check "the panel is drawn" bash -c "[ \"\$(head -c 4 '$T/results/3.2-d30.png' | od -An -tx1 | tr -d ' \n')\" = 89504e47 ]"
finish

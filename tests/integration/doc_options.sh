#!/usr/bin/env bash
# Every command the reference docs give for the project's own programs names options that exist:
# in README.md and docs/*.md (not docs/notebook/, dated history, nor docs/results.md, generated),
# each command of a code block (fenced or indented) and of an `inline span` names a program that
# is built or present (build/bin/hrl-*, the installed launchers hrl-run-sim, hrl-run-robot,
# hrl-spy, hrl-netns-run, scripts/*.sh, tools/spy.sh, the test tools of build/tests/ the docs
# name), and every long option after it (--name, --name=VALUE) appears in that program's -h. An
# option alone (`--repeat N`) is not checked: prose names other tools' options too. The oracle
# is the programs' own usage, so an option renamed or removed in the code, or misspelt in a doc,
# fails here, by file and line; the check is first run on a page of known answers. Runs nothing
# but -h.
# HRL_DOC_OPTIONS_FILES checks other pages instead (HRL_DOC_OPTIONS_DEBUG=1 lists every use found).
# Inside scripts/netns-run.sh.
set -euo pipefail
here=$(cd "$(dirname "$0")/../.." && pwd)
cd "$here"
BIN=${BIN:-$here/build/bin}
DOCS=(${HRL_DOC_OPTIONS_FILES:-README.md $(ls docs/*.md | grep -v '^docs/results\.md$')})
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
pass=0 fail=0
ok() { pass=$((pass + 1)); }
bad() { echo "not ok - $1"; fail=$((fail + 1)); }

# the project's programs: a doc's word (its last path part) -> the program to ask for -h
{
  for b in "$BIN"/*; do [ -x "$b" ] && echo "${b##*/} $b"; done
  echo "hrl-run-sim scripts/run-sim.sh"; echo "hrl-run-robot scripts/run-robot.sh"
  echo "hrl-spy tools/spy.sh"; echo "hrl-netns-run scripts/netns-run.sh"
  for s in scripts/*.sh tools/spy.sh; do [ -x "$s" ] && echo "$s $s"; done
  for t in fault_garbage forge_once can_tap can_vmtool servo_peer probe_tap; do # test tools the docs name
    [ -x "$here/build/tests/$t" ] && echo "$t $here/build/tests/$t"
  done
} >"$work/programs"
[ -s "$work/programs" ] && grep -q '^hrl-train ' "$work/programs" || { echo "not ok - no programs in $BIN (make first)"; exit 1; }

# FILE:LINE<TAB>PROGRAM<TAB>--OPTION for every long option after one of the programs, in each
# code-block line (its comment cut) and each `inline span` (paragraphs joined, so a span may wrap);
# a word that is a program starts a new command (so scripts/netns-run.sh bash -c '... hrl-report
# --live' gives hrl-report's --live)
uses() {
for f in "$@"; do
  awk -v f="$f" -v progs="$work/programs" '
    BEGIN { while ((getline l < progs) > 0) { split(l, a, " "); prog[a[1]] = a[2] } }
    function cmd(text, where,   n, w, k, cur, o) {
      gsub(/&&|\|\||[|;&()'"'"'"]/, " ; ", text)
      n = split(text, w, /[ \t]+/); cur = ""
      for (k = 1; k <= n; k++) {
        if (w[k] == "") continue
        if (w[k] == ";") { cur = ""; continue }
        if (w[k] in prog) { cur = w[k]; continue }
        b = w[k]; sub(/^.*\//, "", b)
        if (w[k] ~ /^(\.\/)?(build\/bin|\/tmp\/hrl\/bin|\/usr\/local\/bin|\$BIN)\/hrl-[a-z-]+$/ && (b in prog)) { cur = b; continue }
        if (w[k] ~ /^(build\/bin|\$BIN)\/hrl-[a-z-]+$/) { print where "\t" w[k] "\t"; cur = ""; continue }
        if (cur != "" && w[k] ~ /^--[a-z]/) {
          o = w[k]; sub(/=.*/, "", o); sub(/[,.:`]+$/, "", o)
          if (o ~ /^--[a-z][a-z0-9-]*$/) print where "\t" cur "\t" o
        }
      }
    }
    function spans(text, line,   s, i, j) {
      s = text
      while ((i = index(s, "`")) > 0) {
        s = substr(s, i + 1); j = index(s, "`"); if (!j) break
        cmd(substr(s, 1, j - 1), f ":" line); s = substr(s, j + 1)
      }
    }
    function flush() { if (buf != "") spans(buf, start); buf = "" }
    /^[ \t]*```/ { flush(); fence = !fence; next }
    fence { t = $0; sub(/[ \t]#.*$/, "", t); cmd(t, f ":" NR); next }
    /^[ \t]*$/ { flush(); blank = 1; next }
    # an indented code block: four spaces after a blank line (or after such a line)
    /^    [^ ]/ && (blank || code) && buf == "" { t = $0; sub(/[ \t]#.*$/, "", t); cmd(t, f ":" NR); code = 1; next }
    { code = 0; blank = 0; if (buf == "") start = NR; buf = buf " " $0 }
    END { flush() }' "$f"
done
}

# check <uses: each use's option in its program's -h; "not ok" lines for the others
checked=0
check() {
while IFS=$'\t' read -r where name opt; do
  if [ -z "$opt" ]; then bad "$where: $name: no such program"; continue; fi
  p=$(awk -v n="$name" '$1 == n { print $2 }' "$work/programs")
  key=${p//\//_}
  [ -f "$work/h$key" ] || "$p" -h >"$work/h$key" 2>&1 || true
  checked=$((checked + 1))
  if grep -qE -- "(^|[^a-z0-9-])${opt}([^a-z0-9-]|$)" "$work/h$key"; then ok
  else bad "$where: $name $opt: not in '$p -h'"; fi
done
}

# the check itself, on a page of known answers: a wrong option and a missing program are
# found, right ones (inline, wrapped, in a block, behind netns-run.sh) are not
cat >"$work/known.md" <<'EOF'
Run `build/bin/hrl-train -c FILE --no-log
--bogus-option` or `hrl-report --info LOG`; `--extract OUT` alone, `--bogus-alone` alone, `git --bogus`.

`--time` of another tool.

    scripts/paper.sh --seeds 3 --bogus-indented

```
scripts/netns-run.sh bash -c 'build/bin/hrl-report --live --idle-exit 2 & build/bin/hrl-ctl --nonesuch'   # --commented
build/bin/hrl-nonesuch --x
```
EOF
uses "$work/known.md" >"$work/known.uses"
got=$(check <"$work/known.uses" | sed 's/^not ok - //' | LC_ALL=C sort | tr '\n' '|')
want="$work/known.md:10: build/bin/hrl-nonesuch: no such program|$work/known.md:1: hrl-train --bogus-option: not in '$BIN/hrl-train -h'|$work/known.md:6: scripts/paper.sh --bogus-indented: not in 'scripts/paper.sh -h'|$work/known.md:9: hrl-ctl --nonesuch: not in '$BIN/hrl-ctl -h'|"
pass=0 fail=0 checked=0
if [ "$got" = "$want" ]; then ok; else bad "the check on a page of known answers found '$got', not '$want'"; fi
[ $(wc -l <"$work/known.uses") = 9 ] && ok || bad "known page: $(wc -l <"$work/known.uses") uses, not 9: $(tr '\n\t' '| ' <"$work/known.uses")"

uses "${DOCS[@]}" >"$work/uses"
[ -n "${HRL_DOC_OPTIONS_DEBUG:-}" ] && cat "$work/uses" >&2
check <"$work/uses"

[ -n "${HRL_DOC_OPTIONS_FILES:-}" ] || [ $checked -gt 20 ] && ok || bad "only $checked options found in ${DOCS[*]}: the extraction is broken"
echo "$(basename "$0"): $checked options checked in ${#DOCS[@]} pages; $pass passed, $fail failed"
[ $fail -eq 0 ]

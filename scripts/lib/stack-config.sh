# Shared by the start scripts: read an INI config as inih does (last value wins; [config] include =
# file, relative to its file, or else found in HRL_CONFIG_PATH's folders, as common/config.c does;
# the scripts put their own config/ folder last in it), with the scripts' own keys [rt] <proc>_priority and <proc>_cpu
# (proc: sim can servo learner planner logger), which no process reads: they are taken from the -c
# file itself (or --set) and left out of the copy the processes get (write_stack_cfg).
# Expects: die(), the array sets (SEC.KEY=VALUE), and sets cfg_lines/script_lines itself.
# shellcheck shell=bash
check_sets() { # each --set is SEC.KEY=VALUE and none is a session key (the script chooses it)
  local s
  for s in "${sets[@]}"; do
    [[ $s =~ ^[A-Za-z0-9_]+\.[A-Za-z0-9_]+=.*$ ]] || die "--set '$s': expected SEC.KEY=VALUE"
    if [[ $s =~ ^(servo|sim|can)\.session= ]]; then die "--set '$s': the session is the script's to choose (HRL_SESSION=N)"; fi
  done
}
# One random token per start, given to hrl-servo and to hrl-sim or hrl-can only, so that a replayed
# log of an earlier run, a second stack or a test tool on the same group cannot drive this plant:
# 63 bits, never 0 (0 means none configured); HRL_SESSION=N chooses it. Sets session.
draw_session() {
  local r
  session=${HRL_SESSION:-}
  if [ -z "$session" ]; then
    for _ in 1 2 3; do
      r=$(od -An -N8 -td8 /dev/urandom | tr -d ' ') && [[ $r =~ ^-?[0-9]+$ ]] || die "cannot read /dev/urandom"
      session=$((r & 0x7fffffffffffffff))
      [ "$session" -gt 0 ] && break
    done
    [ "$session" -gt 0 ] || die "cannot draw a session token"
  fi
  [[ $session =~ ^[0-9]+$ ]] || die "HRL_SESSION='$session': expected a number 0..9223372036854775807"
}
# The stack's own LCM URL, derived from its session (issue 17): LCM has no channel isolation, so two
# stacks on one group and port read each other's ROBOT_STATE, ACTOR_OUTPUT, TRIAL, SUBGOAL (only
# JOINT_COMMAND carries the session). A group 239.255.A.B and a port 20000..59999 from the token's
# bits keep them apart (on one host the port is what separates: Linux delivers a group's datagrams
# to every socket bound to the port). Two stacks share a channel only when their ports collide
# (1 in 40000); the port of a known stack is no secret (see docs/security.md). Sets url.
stack_url() { # stack_url SESSION TTL
  local s=$1
  url="udpm://239.255.$(((s >> 16) & 255)).$(((s >> 24) & 255)):$((20000 + s % 40000))?ttl=$2"
}
# the search path of includes not beside their file: HRL_CONFIG_PATH, then the scripts' config/
# (the source tree's, or PREFIX/share/hrl/config installed); exported for the processes too
HRL_CONFIG_PATH=${HRL_CONFIG_PATH:+$HRL_CONFIG_PATH:}$here/config
export HRL_CONFIG_PATH
find_include() { # find_include DIR VALUE: the file an include names (DIR/VALUE if none is found)
  local d
  case "$2" in /*) printf '%s' "$2"; return ;; esac
  [ -e "$1/$2" ] && { printf '%s' "$1/$2"; return; }
  local IFS=:
  for d in $HRL_CONFIG_PATH; do
    [ -n "$d" ] && [ -e "$d/$2" ] && { printf '%s' "$d/$2"; return; }
  done
  printf '%s' "$1/$2"
}
flatten() { # flatten FILE DEPTH: "sec<TAB>key<TAB>value" lines in reading order
  local f=$1 depth=$2 dir sec key val
  [ "$depth" -le 8 ] || die "$f: includes nested too deep"
  dir=$(dirname "$f")
  while IFS=$'\t' read -r sec key val; do
    if [ "$sec" = config ] && [ "$key" = include ]; then
      val=$(find_include "$dir" "$val")
      [ -r "$val" ] || die "$f: included file $val is missing (nor in HRL_CONFIG_PATH=$HRL_CONFIG_PATH)"
      flatten "$val" $((depth + 1))
    else
      printf '%s\t%s\t%s\n' "$sec" "$key" "$val"
    fi
  done < <(awk '
    { sub(/\r$/, "") }
    /^[ \t]*[;#]/ || /^[ \t]*$/ { next }
    /^[ \t]*\[/ { s = $0; sub(/^[ \t]*\[/, "", s); sub(/\].*$/, "", s); sec = s; next }
    { line = $0; sub(/[ \t];.*$/, "", line); i = index(line, "="); if (!i) next
      k = substr(line, 1, i - 1); v = substr(line, i + 1)
      gsub(/^[ \t]+|[ \t]+$/, "", k); gsub(/^[ \t]+|[ \t]+$/, "", v)
      printf "%s\t%s\t%s\n", sec, k, v }' "$f")
}
own_file_keys() { # the script's keys are read from the -c file itself only
  awk '{ sub(/\r$/, "") } /^[ \t]*\[/ { s = $0; sub(/^[ \t]*\[/, "", s); sub(/\].*$/, "", s); next }
       s == "rt" { line = $0; sub(/[ \t];.*$/, "", line); i = index(line, "="); if (!i) next
         k = substr(line, 1, i - 1); v = substr(line, i + 1)
         gsub(/^[ \t]+|[ \t]+$/, "", k); gsub(/^[ \t]+|[ \t]+$/, "", v)
         if (k ~ /^(sim|can|servo|learner|planner|logger)_(priority|cpu)$/) printf "%s\t%s\t%s\n", s, k, v }' "$1"
}
is_script_key() { [ "$1" = rt ] && [[ $2 =~ ^(sim|can|servo|learner|planner|logger)_(priority|cpu)$ ]]; }
cfg_lines=""
script_lines=""
cfg_get() { # cfg_get SEC KEY DEFAULT: --set first, then the config, then DEFAULT
  local v="" s found=0
  for s in "${sets[@]}"; do
    [ "${s%%=*}" = "$1.$2" ] && { v=${s#*=}; found=1; }
  done
  if [ $found = 0 ]; then
    if is_script_key "$1" "$2"; then
      v=$(printf '%s' "$script_lines" | awk -F'\t' -v s="$1" -v k="$2" '$1 == s && $2 == k { v = $3; f = 1 } END { if (f) print v; else exit 1 }') && found=1
    else
      v=$(printf '%s' "$cfg_lines" | awk -F'\t' -v s="$1" -v k="$2" '$1 == s && $2 == k { v = $3; f = 1 } END { if (f) print v; else exit 1 }') && found=1
    fi
  fi
  [ $found = 1 ] && printf '%s' "$v" || printf '%s' "$3"
}


# write_stack_cfg IN OUT: the copy the processes read, the scripts' keys dropped, relative
# includes made absolute (resolved as flatten does)
write_stack_cfg() {
local inc=() v
while IFS= read -r v; do inc+=("$(find_include "$(dirname "$1")" "$v")"); done < <(awk '
  { raw = $0; sub(/\r$/, "", raw) }
  raw ~ /^[ \t]*\[/ { s = raw; sub(/^[ \t]*\[/, "", s); sub(/\].*$/, "", s); sec = s; next }
  { line = raw; sub(/[ \t];.*$/, "", line); i = index(line, "="); if (!i) next
    k = substr(line, 1, i - 1); v = substr(line, i + 1); gsub(/^[ \t]+|[ \t]+$/, "", k); gsub(/^[ \t]+|[ \t]+$/, "", v) }
  sec == "config" && k == "include" { print v }' "$1")
awk -v incs="$(printf '%s\n' "${inc[@]}")" '
  BEGIN { n = split(incs, inc, "\n"); j = 0 }
  { raw = $0; sub(/\r$/, "", raw) }
  raw ~ /^[ \t]*\[/ { s = raw; sub(/^[ \t]*\[/, "", s); sub(/\].*$/, "", s); sec = s; print raw; next }
  { line = raw; sub(/[ \t];.*$/, "", line); i = index(line, "=")
    k = i ? substr(line, 1, i - 1) : ""; v = i ? substr(line, i + 1) : ""
    gsub(/^[ \t]+|[ \t]+$/, "", k); gsub(/^[ \t]+|[ \t]+$/, "", v) }
  sec == "rt" && k ~ /^(sim|can|servo|learner|planner|logger)_(priority|cpu)$/ { next }
  sec == "config" && k == "include" { print "include = " inc[++j]; next }
  { print raw }' "$1" >"$2"
}
# Provenance of a run folder (issue 22): what ran, from which commit, with which configuration.
record_run() { # record_run DIR ARGV...: DIR/commit (the programs' git commit), DIR/command (ARGV)
  local v
  v=$("$BIN/hrl-planner" --version) || die "$BIN/hrl-planner --version failed"
  sed -n 's/.* (commit \(.*\))$/\1/p' <<<"$v" >"$1/commit"
  printf -v v '%q ' "${@:2}"
  printf '%s\n' "${v% }" >"$1/command"
  : >"$1/versions"
}
record_config() { # record_config DIR NAME CMD...: CMD --print-config into DIR/config-NAME.ini, its version into DIR/versions
  local d=$1 n=$2 a; shift 2
  for a in "$@"; do [[ $a == "$BIN"/hrl-* ]] && { "$a" --version >>"$d/versions"; break; }; done
  "$@" --print-config >"$d/config-$n.ini" 2>"$d/config-$n.err" ||
    die "$n: --print-config failed: $(head -n 1 "$d/config-$n.err")"
  rm -f "$d/config-$n.err"
}

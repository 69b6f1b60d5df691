#!/usr/bin/env bash
# Every shell block of README.md and docs/operating.md marked as safe to run (its fence opens with
# ```sh safe) runs as written and exits 0: each in its own bash -eo pipefail, from the source
# tree, within 120 s, with a /tmp of its own (a tmpfs in a private mount namespace: what a block
# writes there is gone after it, and no other engineer's /tmp is touched), in this private
# network. A safe block writes nothing into the source tree: git status is the same after it.
# The marked set is kept small and fast. Inside scripts/netns-run.sh.
set -euo pipefail
here=$(cd "$(dirname "$0")/../.." && pwd)
DOCS=(README.md docs/operating.md)
if [ "${HRL_DOC_BLOCKS_INNER:-0}" != 1 ]; then
  exec unshare -m --propagation private env HRL_DOC_BLOCKS_INNER=1 bash "$0" "$@"
fi
mount -t tmpfs none /tmp
cd "$here"
pass=0 fail=0
ok() { echo "ok - $1"; pass=$((pass + 1)); }
bad() { echo "not ok - $1"; fail=$((fail + 1)); }
mkdir /tmp/.blocks
# one file per marked block: /tmp/.blocks/N (its text), N.where (file:line of its fence)
for f in "${DOCS[@]}"; do
  awk -v f="$f" -v d=/tmp/.blocks '
    BEGIN { id = f; gsub(/[\/.]/, "_", id) }
    /^```sh safe[ \t]*$/ { file = d "/" id "-" (++k); print f ":" NR >(file ".where"); close(file ".where"); on = 1; next }
    on && /^```/ { on = 0; close(file); next }
    on { print >>file }' "$f"
done
blocks=$(ls /tmp/.blocks | grep -v '\.where$' || true)
[ -n "$blocks" ] && ok "$(wc -w <<<"$blocks") marked blocks in ${DOCS[*]}" || bad "no block marked sh safe in ${DOCS[*]}"
before=$(git status --porcelain 2>/dev/null)
for b in $blocks; do
  where=$(cat "/tmp/.blocks/$b.where")
  cmds=$(grep -v '^[[:space:]]*$' "/tmp/.blocks/$b" | head -c 120 | tr '\n' ';')
  set +e
  (cd "$here" && env -u MAKEFLAGS -u MAKELEVEL -u MFLAGS timeout 120 bash -eo pipefail "/tmp/.blocks/$b") >"/tmp/.blocks/$b.out" 2>&1
  rc=$?
  set -e
  if [ $rc -eq 0 ]; then ok "$where runs as written: $cmds"; else
    bad "$where: exit $rc: $cmds: $(tail -n 3 "/tmp/.blocks/$b.out" | tr '\n' ' ')"; fi
  after=$(git status --porcelain 2>/dev/null)
  [ "$after" = "$before" ] || { bad "$where changed the source tree: $(diff <(echo "$before") <(echo "$after") | tail -n 3 | tr '\n' ' ')"; before=$after; }
done
echo "$(basename "$0"): $pass passed, $fail failed"
[ $fail -eq 0 ]

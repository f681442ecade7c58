#!/usr/bin/env bash
# After a campaign of `tests/fuzz/run.sh --ledger`: commits what it added,
# the new lines of tests/fuzz/ledger.tsv and the inputs merged into
# tests/fuzz/corpus/, as one commit of those paths alone (whatever else is
# staged or changed stays as it is). Refuses while a harness is still being
# fuzzed in this tree, when the ledger has a bad line, when a line the last
# commit had was changed (the ledger is only appended to), when a corpus file
# was changed or removed (a merge only adds), or when the merged corpora do not
# replay in the test build (tests/fuzz/replay.sh, suite fuzz_replay).
#
#   tests/fuzz/ledger_commit.sh      (make fuzz-commit)
set -u
cd "$(dirname "$0")/../.."
L=tests/fuzz/ledger.tsv
die() { echo "fuzz-commit: $*"; exit 1; }
for f in build/fuzz/*.lock; do
  [ -f "$f" ] || continue
  exec {fd}>"$f"
  flock -n "$fd" || die "$(basename "$f" .lock) is still being fuzzed (run.sh holds $f): wait for the campaign to end"
  exec {fd}>&-
done
[ -f "$L" ] || die "no $L: no run.sh --ledger ran here"
python3 tests/fuzz/ledger.py check "$L" >/dev/null || exit 1
T=$(mktemp -d /tmp/fuzz_commit.XXXXXX)
trap 'rm -rf "$T"' EXIT
git show HEAD:"$L" >"$T/old" 2>/dev/null || : >"$T/old"
old_bytes=$(wc -c <"$T/old")
cmp -s -n "$old_bytes" "$T/old" "$L" || die "$L: a line of the last commit was changed (the ledger is only appended to; git diff $L)"
tail -c +"$((old_bytes + 1))" "$L" | grep -v -e '^#' -e '^date	' -e '^$' >"$T/new"
changed=$(git status --porcelain --untracked-files=all -- tests/fuzz/corpus | grep -v '^?? ')
[ -z "$changed" ] || die "corpus files changed or removed (a merge only adds): $(head -3 <<<"$changed" | tr '\n' ' ')"
added=$(git status --porcelain --untracked-files=all -- tests/fuzz/corpus | grep -c '^?? ')
[ -s "$T/new" ] || [ "$added" -gt 0 ] || die "nothing to commit: no new ledger line, no new corpus file"

echo "fuzz-commit: replaying the corpora in the test build (tests/fuzz/replay.sh)"
make --no-print-directory -s -j2 $(for s in tests/fuzz/fuzz_*.c tests/fuzz/fuzz_*.cpp; do
  n=${s##*/fuzz_}; echo "build/tests/fuzz_${n%.*}_replay"; done) >"$T/make.log" 2>&1 ||
  { tail -20 "$T/make.log"; die "the replay build failed"; }
tests/fuzz/replay.sh >"$T/replay.log" 2>&1 || { grep -A20 '^FAIL' "$T/replay.log" | head -40; die "the corpora do not replay"; }

runs=$(grep -c . "$T/new")
{
  if [ "$runs" -gt 0 ]; then
    echo "Fuzzing ledger: $runs runs ($(head -1 "$T/new" | cut -f1) .. $(tail -1 "$T/new" | cut -f1)), corpora +$added inputs ($(du -sh tests/fuzz/corpus | cut -f1))"
  else
    echo "Fuzzing corpora: +$added inputs ($(du -sh tests/fuzz/corpus | cut -f1))"
  fi
  echo
  echo "The runs (tests/fuzz/run.sh --ledger; harness, commit, executions, CPU s, findings, edges, features, corpus files):"
  awk -F'\t' '{ printf "  %-8s %s %12s %9s s %2s %6s %6s %6s\n", $3, $2, $5, $6, $7, $8, $9, $12 }' "$T/new"
  echo
  echo "The ledger now (tests/fuzz/ledger.py summary):"
  python3 tests/fuzz/ledger.py summary "$L" | sed 's/^/  /'
} >"$T/msg"
git add -- "$L" tests/fuzz/corpus
git commit -q -F "$T/msg" -- "$L" tests/fuzz/corpus || die "git commit failed"
git log -1 --stat=100 --format='%h %s' | tail -3
cat "$T/msg"

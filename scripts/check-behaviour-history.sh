#!/usr/bin/env bash
# Checks that every commit of a range keeps the CPU quickstart's first-second loads.csv
# identical to the golden copy of the range's first commit (tests/golden/quickstart_1s_loads.csv):
# a refactoring that claims "behaviour unchanged" is held to it commit by commit.
#   scripts/check-behaviour-history.sh FIRST LAST
# Builds each commit (CPU backend only) in a worktree under ${TMPDIR:-/tmp}.
set -euo pipefail
cd "$(dirname "$0")/.."
first=$1
last=${2:-HEAD}
work=${TMPDIR:-/tmp}/icedem-history
golden=$(mktemp)
trap 'rm -f "$golden"' EXIT
git show "$first:tests/golden/quickstart_1s_loads.csv" >"$golden"
[ -d "$work" ] || git worktree add -f --detach "$work" "$first" >/dev/null
status=0
for c in $(git rev-list --reverse "$first^..$last"); do
  git -C "$work" checkout -q --detach "$c"
  cmake -S "$work" -B "$work/build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DICEDEM_CUDA=OFF >/dev/null
  cmake --build "$work/build" --target icedem >/dev/null
  if OMP_NUM_THREADS=${OMP_NUM_THREADS:-2} tests/cli/behaviour_unchanged.sh "$work/build/app/icedem" scenes/quickstart.toml \
    "$golden" >/dev/null; then
    echo "$(git log -1 --format='%h %s' "$c" | cut -c1-90): identical"
  else
    echo "$(git log -1 --format='%h %s' "$c" | cut -c1-90): DIFFERS"
    status=1
  fi
done
exit $status

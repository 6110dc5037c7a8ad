#!/usr/bin/env bash
# Claim: every C++ and CUDA source of the project is formatted as .clang-format says
# (clang-format --dry-run --Werror). To format: scripts/check-format.sh --fix
set -euo pipefail
cd "$(dirname "$0")/.."
command -v clang-format >/dev/null || { echo "FAIL: clang-format is not installed (scripts/setup-debian.sh installs it)"; exit 1; }
mapfile -t files < <(git ls-files 'sim/*.h' 'sim/*.cpp' 'sim/*.cu' 'sim/*.cuh' 'app/*.h' 'app/*.cpp' 'render/*.h' \
  'render/*.cpp' 'render/*.cu' 'tests/*.h' 'tests/*.cpp' 'bench/*.h' 'bench/*.cpp')
if [ "${1:-}" = "--fix" ]; then
  clang-format -i "${files[@]}"
  exit 0
fi
if ! clang-format --dry-run --Werror "${files[@]}" 2>"${TMPDIR:-/tmp}/icedem-format.log"; then
  grep -E "^[^ ].*: (error|warning):" "${TMPDIR:-/tmp}/icedem-format.log" | cut -d: -f1 | sort | uniq -c | sed 's/^/  /'
  echo "FAIL: the files above are not formatted; run scripts/check-format.sh --fix"
  exit 1
fi
echo "PASS: ${#files[@]} files formatted"

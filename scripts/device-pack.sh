#!/usr/bin/env bash
# Packs what a device call carries (../shared/device/README.md): the four binaries of the
# sm_90 build, stripped and xz-compressed, into .gpu/ (ignored by git, about 3.5 MB) with the
# commit they were built from, and the shared libraries the GPU machine lacks into .devrt/
# (bundle-runtime.sh). Then a call carries [".gpu", ".gl", ".devrt"] and runs
# scripts/device-call.sh.
# With BASELINE_ICEDEM (an icedem binary of an earlier commit, BASELINE_COMMIT), that binary
# goes in as .gpu/base-icedem.xz with that commit's scenes (.gpu/base-scenes.tar), and the
# device's checks time it beside the new one (bench/gpu_checks.sh).
#   scripts/device-pack.sh [BUILD_DIR]
#   BASELINE_ICEDEM=/path/icedem BASELINE_COMMIT=abc1234 scripts/device-pack.sh
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
bins=(app/icedem tests/icedem_tests tests/icedem_gpu_render_tests tests/icedem_render_tests)
for b in "${bins[@]}"; do
  [ -x "$build/$b" ] || { echo "device-pack: $build/$b: not built" >&2; exit 2; }
done
mkdir -p .gpu
for b in "${bins[@]}"; do
  n=$(basename "$b")
  strip -o ".gpu/$n" "$build/$b"
  xz -T2 -f ".gpu/$n"  # .gpu/NAME.xz
done
rm -f .gpu/base-icedem.xz .gpu/base-scenes.tar
if [ -n "${BASELINE_ICEDEM:-}" ]; then
  : "${BASELINE_COMMIT:?device-pack: BASELINE_ICEDEM needs BASELINE_COMMIT, the commit it was built from}"
  strip -o .gpu/base-icedem "$BASELINE_ICEDEM"
  xz -T2 -f .gpu/base-icedem
  git archive --format=tar -o .gpu/base-scenes.tar "$BASELINE_COMMIT" scenes
fi
git rev-parse --short HEAD >.gpu/commits.txt
[ -d .gl ] || ../shared/device/fetch-gl.sh
../shared/device/bundle-runtime.sh "${bins[@]/#/$build/}"
du -sh .gpu .gl .devrt

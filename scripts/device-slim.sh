#!/usr/bin/env bash
# The working tree that a device call sends is limited to 64 MiB with what it carries; with
# FFmpeg's libraries in .devrt/ (about 33 MB) the tracked films of media/ no longer fit. Before
# a call, `scripts/device-slim.sh away` moves media/*.mp4 (not needed on the device) into
# .slim/, which git ignores; after it, `scripts/device-slim.sh back` puts them back. Nothing
# else is touched, and `back` refuses to overwrite a film that is in media/ again.
#   scripts/device-slim.sh away|back
set -euo pipefail
cd "$(dirname "$0")/.."
grep -qx '/.slim/' .git/info/exclude 2>/dev/null || echo /.slim/ >>.git/info/exclude
case "${1:-}" in
  away)
    mkdir -p .slim
    for f in media/*.mp4; do
      [ -f "$f" ] || continue
      [ -e ".slim/$(basename "$f")" ] && { echo "device-slim: .slim/$(basename "$f") exists; run back first" >&2; exit 1; }
      mv "$f" .slim/
    done
    ;;
  back)
    for f in .slim/*.mp4; do
      [ -f "$f" ] || continue
      [ -e "media/$(basename "$f")" ] && { echo "device-slim: media/$(basename "$f") exists; not overwritten" >&2; exit 1; }
      mv "$f" media/
    done
    ;;
  *)
    echo "usage: scripts/device-slim.sh away|back" >&2
    exit 2
    ;;
esac
du -sh --exclude=.git --exclude=build --exclude=.slim . | sed 's/^/device-slim: the tree that travels (with .gpu, .gl, .devrt): /'

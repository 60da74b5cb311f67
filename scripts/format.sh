#!/usr/bin/env bash
# The tree's C++ style is .clang-format; this applies it or checks it.
#   scripts/format.sh          # reformat every tracked C++ source in place
#   scripts/format.sh --check  # exit 1 and name the files that differ (scripts/test.sh runs this)
# clang-format 14 (Debian's clang-format-14, installed by scripts/setup.sh): another version may
# lay out a few constructs differently, so the check names its version.
set -euo pipefail
cd "$(dirname "$0")/.."
CF=$(command -v clang-format-14 || command -v clang-format || true)
[ -n "$CF" ] || { echo "format: clang-format-14 is not installed (scripts/setup.sh installs it)" >&2; exit 2; }
# the tracked sources; outside a git checkout (an unpacked archive), the sources of the tree
mapfile -t FILES < <(git ls-files '*.cpp' '*.hpp' '*.h' '*.cc' 2>/dev/null)
if [ ${#FILES[@]} -eq 0 ]; then
  mapfile -t FILES < <(find src tests bench fuzz python examples -type f \( -name '*.cpp' -o \
                         -name '*.hpp' -o -name '*.h' -o -name '*.cc' \) 2>/dev/null | sort)
fi
[ ${#FILES[@]} -gt 0 ] || { echo "format: no C++ sources found" >&2; exit 2; }
if [ "${1:-}" = "--check" ]; then
  LOG=$(mktemp)
  trap 'rm -f "$LOG"' EXIT
  "$CF" --dry-run -Werror "${FILES[@]}" 2> "$LOG" || {
    echo "format: these files differ from .clang-format ($("$CF" --version)); run scripts/format.sh:" >&2
    grep -o '^[^:]*:[0-9]*:[0-9]*: error' "$LOG" | cut -d: -f1 | sort -u >&2
    exit 1
  }
  echo "format: ${#FILES[@]} sources follow .clang-format"
else
  "$CF" -i "${FILES[@]}"
fi

#!/usr/bin/env bash
# Formats the sources (every tracked *.cpp, *.h and *.proto) with clang-format-14 and the
# repository's .clang-format.
#   scripts/format.sh --check   lists the files that are not formatted, exit 1 if there are any
#   scripts/format.sh           rewrites them in place (review the diff)
#   scripts/format.sh [--check] FILE...   only those files
set -euo pipefail
cd "$(dirname "$0")/.."
CLANG_FORMAT=${CLANG_FORMAT:-clang-format-14}
command -v "$CLANG_FORMAT" >/dev/null ||
  { echo "format: $CLANG_FORMAT is missing (scripts/setup.sh installs clang-format-14)" >&2; exit 2; }

check=0
files=()
for a in "$@"; do
  case "$a" in
    --check) check=1 ;;
    -h | --help) sed -n '2,6p' "$0"; exit 0 ;;
    *) files+=("$a") ;;
  esac
done
if [ ${#files[@]} -eq 0 ]; then
  mapfile -t files < <(git ls-files '*.cpp' '*.h' '*.proto')
fi

if [ "$check" = 0 ]; then
  "$CLANG_FORMAT" -i --style=file "${files[@]}"
  echo "format: formatted ${#files[@]} files"
  exit 0
fi
bad=()
for f in "${files[@]}"; do
  "$CLANG_FORMAT" --dry-run --Werror --style=file "$f" >/dev/null 2>&1 || bad+=("$f")
done
if [ ${#bad[@]} -gt 0 ]; then
  printf '%s\n' "${bad[@]}"
  echo "format: ${#bad[@]} of ${#files[@]} files are not formatted (run scripts/format.sh)" >&2
  exit 1
fi
echo "format: all ${#files[@]} files are formatted"

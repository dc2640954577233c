#!/usr/bin/env bash
# Every C++ source of the project in the style of .clang-format (Debian's
# clang-format 14): lists the files that differ and fails. To format:
#   git ls-files '*.cpp' '*.hpp' | xargs clang-format -i
# Usage: check_format.sh SOURCE_DIR
set -euo pipefail
src=${1:-$(dirname "$0")/..}
cd "$src"
command -v clang-format >/dev/null || { echo "check_format: clang-format is not installed (cmake/debian-packages.txt)"; exit 1; }
if git rev-parse --is-inside-work-tree >/dev/null 2>&1; then
  mapfile -t files < <(git ls-files '*.cpp' '*.hpp')
else
  mapfile -t files < <(find engine kernels samples tests bench fuzz python -name '*.cpp' -o -name '*.hpp' | sort)
fi
bad=()
for f in "${files[@]}"; do
  [ -f "$f" ] || continue
  clang-format --dry-run -Werror "$f" >/dev/null 2>&1 || bad+=("$f")
done
if [ ${#bad[@]} -gt 0 ]; then
  echo "check_format: ${#bad[@]} of ${#files[@]} files are not formatted (clang-format -i FILE):"
  printf '  %s\n' "${bad[@]}"
  exit 1
fi
echo "check_format: ${#files[@]} files formatted"

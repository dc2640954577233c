#!/usr/bin/env bash
# Every function short enough to read (docs/design.md, "Code"): at most 80
# lines in engine/ and kernels/, 120 in samples/ and python/, as counted by
# Debian's pmccabe (its column 5, the lines of the function). pmccabe cannot
# parse `namespace a::b {` (it then reports nothing for the file), so each
# file is measured through a copy where that is `namespace a { namespace b {`
# (and digit separators, which it takes for character literals, and the
# "class" of "enum class", which it takes for a class scope, go);
# a file pmccabe still cannot parse fails the check instead of passing
# silently. Usage: check_function_length.sh SOURCE_DIR
set -euo pipefail
src=${1:-$(dirname "$0")/..}
command -v pmccabe >/dev/null || { echo "check_function_length: pmccabe is not installed (cmake/debian-packages.txt)"; exit 1; }
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
status=0 files=0 functions=0
check() {  # DIR LIMIT
  local dir=$1 limit=$2 f copy err
  while IFS= read -r f; do
    files=$((files + 1))
    copy="$tmp/$(basename "$f")"
    sed -e 's/^namespace \([A-Za-z_][A-Za-z_0-9]*\)::\([A-Za-z_][A-Za-z_0-9]*\) {/namespace \1 { namespace \2 {/' \
        -e "s/\([0-9]\)'\([0-9]\)/\1\2/g" \
        -e 's#^}  // namespace \([A-Za-z_][A-Za-z_0-9]*\)::\([A-Za-z_][A-Za-z_0-9]*\)$#} }#' "$f" > "$copy"
    if ! out=$(pmccabe -v "$copy" 2>"$tmp/err") || [ -s "$tmp/err" ]; then
      echo "$f: pmccabe cannot parse it: $(head -1 "$tmp/err")"; status=1; continue
    fi
    while IFS=$'\t' read -r _ _ _ _ lines where; do
      [[ "$lines" =~ ^[0-9]+$ ]] || continue
      functions=$((functions + 1))
      if [ "$lines" -gt "$limit" ]; then
        echo "$f: ${where#*: } has $lines lines (limit $limit)"; status=1
      fi
    done <<<"$out"
  done < <(find "$src/$dir" -name '*.cpp' -o -name '*.hpp' | sort)
}
check engine 80
check kernels 80
check samples 120
check python 120
echo "check_function_length: $functions functions in $files files$([ $status -eq 0 ] && echo ", none over the limits")"
exit $status

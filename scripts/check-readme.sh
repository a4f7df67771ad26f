#!/usr/bin/env bash
# The README's usage example must be examples/readme_example.cpp, verbatim (CI compiles and
# runs that file, so the README cannot drift from code that works).
set -euo pipefail
cd "$(dirname "$0")/.."
snippet=$(awk '/<!-- readme-example:begin -->/{f=1; next} /<!-- readme-example:end -->/{f=0} f' README.md |
          sed '1{/^```/d}; ${/^```/d}')
if ! diff <(printf '%s\n' "$snippet") examples/readme_example.cpp > /dev/null; then
  echo "README.md's example differs from examples/readme_example.cpp:" >&2
  diff <(printf '%s\n' "$snippet") examples/readme_example.cpp >&2 || true
  exit 1
fi
echo "README example matches examples/readme_example.cpp"

#!/usr/bin/env bash
# tools/check_docs.py on a fixture with one broken link, one broken heading and one missing path of
# each kind: it must exit 1 and print exactly the lines of expected.txt (none for the fixture's good
# links, headings and paths).
# Usage: bash tests/docs/checker_test.sh SOURCE_DIR
set -uo pipefail
source_dir=$1
fixture=$source_dir/tests/data/docs_check
out=$(/usr/bin/python3 "$source_dir/tools/check_docs.py" "$fixture")
rc=$?
if ((rc != 1)); then
  echo "check_docs.py exited $rc on the fixture, expected 1; it printed:" >&2
  printf '%s\n' "$out" >&2
  exit 1
fi
diff <(printf '%s\n' "$out") "$fixture/expected.txt"

# The CLI test scripts' one check: sourced, it gives `check NAME CONDITION...` (runs CONDITION,
# prints ok or FAILED with NAME, counts both) and `checks_done` (prints the counts; its status
# is non-zero when any check failed, so a script ends with it).
failures=0
passes=0
check() {  # check NAME CONDITION...
  local name=$1
  shift
  if "$@"; then echo "ok: $name"; passes=$((passes + 1)); else echo "FAILED: $name"; failures=$((failures + 1)); fi
}
checks_done() {
  echo "$passes passed, $failures failed"
  [ "$failures" -eq 0 ]
}

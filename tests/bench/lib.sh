# Sourced by tests/bench/bench_*.sh: one row of make bench's table.
#
#   bench_row FIGURE GOAL MEASURED PEER RATIO
#
# FIGURE what is measured; GOAL the target as text ("<= 1500 instr",
# ">= 5x KDL"); MEASURED the figure with its unit; PEER what it is set
# against in the same run (a peer measured beside it, or the limit); RATIO
# the measured figure over the goal, written so that >= 1 means the goal is
# met ("1.23", or "-" when there is none). Rows go to $BENCH_ROWS (set by
# tests/bench/run.sh; a bench run alone prints its rows instead).
bench_row() {
  local row
  row=$(printf '%s\t%s\t%s\t%s\t%s' "$1" "$2" "$3" "$4" "$5")
  if [ -n "${BENCH_ROWS:-}" ]; then
    printf '%s\n' "$row" >>"$BENCH_ROWS"
  else
    printf 'row: %s\n' "$row"
  fi
}

# goal_ratio MEASURED GOAL le|ge -> measured over goal as ">= 1 is met".
goal_ratio() {
  awk -v m="$1" -v g="$2" -v d="$3" 'BEGIN {
    if (m <= 0 || g <= 0) { print "-"; exit }
    printf "%.2f", d == "le" ? g / m : m / g }'
}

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

# ratio_fmt X [DIGITS]: X with DIGITS decimals (default 2), rounded, except
# that a ratio below 1 never reads 1 or more (18701 of 18702 SYNCs is 0.99,
# not 1.00: ">= 1" is "the goal is met").
ratio_fmt() {
  awk -v x="$1" -v d="${2:-2}" 'BEGIN {
    s = sprintf("%." d "f", x)
    if (x < 1 && s + 0 >= 1) s = sprintf("%." d "f", 1 - 10 ^ -d)
    print s }'
}
# goal_ratio MEASURED GOAL le|ge -> measured over goal as ">= 1 is met".
goal_ratio() {
  local r
  r=$(awk -v m="$1" -v g="$2" -v d="$3" 'BEGIN {
    if (m <= 0 || g <= 0) { print "-"; exit }
    printf "%.9g", d == "le" ? g / m : m / g }')
  if [ "$r" = - ]; then echo -; else ratio_fmt "$r"; fi
}

# Golden images: the pinned renderer settings, the case list and the
# comparer. Sourced by tests/cli/test_render.sh (which prints TAP) and by
# scripts/golden-update.sh (which rewrites the images).
#
# Settings: llvmpipe with 128-bit vectors and 2 threads, shader cache in the
# build folder. testdata/golden/RENDERER records the renderer the images
# were made with: when this machine reports the same, images must match
# exactly; otherwise within GOLDEN_MAX per channel on at most GOLDEN_PERCENT
# of the pixels (another CPU path can move a few values by one).

GOLDEN_DIR="$AB_ROOT/testdata/golden"
GOLDEN_CASES="$AB_ROOT/tests/golden/cases.txt"
GOLDEN_MAX=2
GOLDEN_PERCENT=1
GOLDEN_SIZE=128x128

golden_env() {
  export GALLIUM_DRIVER=llvmpipe
  export LP_NATIVE_VECTOR_WIDTH=128
  export LP_NUM_THREADS=2
  export MESA_SHADER_CACHE_DIR="${AB_BUILD:-$AB_ROOT/build}/mesa-cache"
}

# golden_each FUNC: calls FUNC NAME NEEDS ARGS... for every case.
golden_each() {
  _fn=$1
  while read -r _name _needs _args; do
    case "$_name" in ''|'#'*) continue ;; esac
    _args=$(printf '%s' "$_args" | sed -e "s|@S@|$AB_SHARED/testdata|g" -e "s|@R@|$AB_ROOT|g")
    # shellcheck disable=SC2086
    "$_fn" "$_name" "$_needs" $_args
  done < "$GOLDEN_CASES"
}

# golden_render OUT.png ARGS...: renders one case; prints the renderer line
# ("llvmpipe (...), OpenGL ...") on success.
golden_render() {
  _out=$1; shift
  golden_env
  _log=$("$AB_BIN" render "$@" --size "$GOLDEN_SIZE" --png "$_out" 2>&1) || {
    printf '%s\n' "$_log" >&2; return 1; }
  printf '%s\n' "$_log" | sed -n 's/^rendered .* on //p' | tail -n 1
}

# golden_compare NAME ACTUAL.png RENDERER: 0 when ACTUAL matches the golden
# (exactly on the recorded renderer, else within tolerance). On failure the
# expected, actual and heatmap images go to $AB_BUILD/golden-fail/ and the
# reason is in $GOLDEN_WHY.
golden_compare() {
  _name=$1 _actual=$2 _renderer=$3
  _expect="$GOLDEN_DIR/$_name.png"
  _fail="${AB_BUILD:-$AB_ROOT/build}/golden-fail"
  GOLDEN_WHY=""
  if [ ! -f "$_expect" ]; then
    GOLDEN_WHY="no golden image $_expect (make golden-update)"
    return 1
  fi
  _recorded=$(cat "$GOLDEN_DIR/RENDERER" 2>/dev/null)
  if [ "$_renderer" = "$_recorded" ]; then
    _limits="--max 0"
  else
    _limits="--max $GOLDEN_MAX --percent $GOLDEN_PERCENT"
  fi
  mkdir -p "$_fail"
  # shellcheck disable=SC2086
  _res=$("$AB_BIN" diff "$_expect" "$_actual" $_limits --heatmap "$_fail/$_name.heatmap.png" 2>&1)
  _rc=$?
  if [ "$_rc" -eq 0 ]; then
    rm -f "$_fail/$_name.heatmap.png" "$_fail/$_name.expected.png" "$_fail/$_name.actual.png"
    return 0
  fi
  cp "$_expect" "$_fail/$_name.expected.png"
  cp "$_actual" "$_fail/$_name.actual.png"
  GOLDEN_WHY="$(printf '%s' "$_res" | tr '\n' ' ') (limits $_limits; renderer '$_renderer', recorded '$_recorded'); see $_fail/$_name.{expected,actual,heatmap}.png; if the change is intended: make golden-update"
  return 1
}

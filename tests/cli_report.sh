#!/usr/bin/env bash
# umbra report (docs/outputs.md, "The report page and the video"). Usage: cli_report.sh UMBRA SOURCE_DIR MODE [REQUIRED]
#   input  unusable directories: exit 2 with file and line; usage errors exit 1
#   page   the page in headless Chromium: no console errors, the slider (URL
#          fragment, keys, clicks on a curve) moves the frame and every cursor,
#          screenshots differ between steps, strings from the files stay text
#   video  --video with ffmpeg: H.264 with one frame per PNG (gaps too), exit 2
#          and the message without ffmpeg, nothing partial on failure
# Skips (77) when chromium or ffmpeg is missing, unless REQUIRED is 1 (CI:
# UMBRA_REQUIRE_REPORT_TOOLS), where that fails.
set -u
umbra=$1; src=$2; mode=$3; required=${4:-0}
fail=0
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
out=$tmp/out
# check RC PATTERN CMD...: exit code RC, output matching PATTERN.
check() {
  local want=$1 pat=$2; shift 2
  timeout 120 "$@" >"$out" 2>&1; local rc=$?
  if [ "$rc" != "$want" ]; then echo "FAIL (rc $rc, want $want): $*"; cat "$out"; fail=1; return; fi
  grep -q -- "$pat" "$out" || { echo "FAIL (no '$pat'): $*"; cat "$out"; fail=1; }
}
need() {  # TOOL: present, or skip (77) / fail when required
  command -v "$1" >/dev/null && return 0
  if [ "$required" = 1 ]; then echo "FAIL: $1 is required (UMBRA_REQUIRE_REPORT_TOOLS) but not on PATH"; exit 1; fi
  echo "SKIP: $1 is not installed (cmake/debian-packages.txt)"; exit 77
}
# A run of the bundled scenario with its frames: T.
run_dir() {
  check 0 "wrote" "$umbra" run --out "$tmp/T" --frames --steps 40
  [ "$(ls "$tmp/T/frames" | wc -l)" = 40 ] || { echo "FAIL: run --frames --steps 40 wrote $(ls "$tmp/T/frames" | wc -l) frames"; exit 1; }
}

mode_input() {
  run_dir
  check 0 "usage: umbra report DIR" "$umbra" report --help
  check 1 "DIR is required" "$umbra" report
  check 1 "not expected: --bogus" "$umbra" report "$tmp/T" --bogus
  check 1 "--fps needs --video" "$umbra" report "$tmp/T" --fps 5
  check 1 "--fps" "$umbra" report "$tmp/T" --video "$tmp/v.mp4" --fps 0
  mkdir -p "$tmp/empty"
  check 2 "empty/steps.csv: no such file" "$umbra" report "$tmp/empty"
  check 2 "nonexistent/steps.csv: no such file" "$umbra" report "$tmp/nonexistent"
  local d
  for d in trunc short nan order nojson badjson array header rows; do
    mkdir -p "$tmp/$d" && cp "$tmp/T/steps.csv" "$tmp/T/summary.json" "$tmp/$d/"
  done
  # Cut inside a line (no line end): ten whole lines and 20 bytes of the next
  # (a cut at a fixed byte could fall on a line end, as the step times vary).
  { head -n 10 "$tmp/T/steps.csv"; sed -n 11p "$tmp/T/steps.csv" | head -c 20; } > "$tmp/trunc/steps.csv"
  awk -F, -v OFS=, 'NR == 6 { NF = 12 } { print }' "$tmp/T/steps.csv" > "$tmp/short/steps.csv"
  awk -F, -v OFS=, 'NR == 8 { $3 = "abc" } { print }' "$tmp/T/steps.csv" > "$tmp/nan/steps.csv"
  awk 'NR == 4 { held = $0; next } NR == 5 { print; print held; next } { print }' "$tmp/T/steps.csv" > "$tmp/order/steps.csv"
  rm "$tmp/nojson/summary.json"
  head -c 300 "$tmp/T/summary.json" > "$tmp/badjson/summary.json"
  echo '[1, 2]' > "$tmp/array/summary.json"
  sed '1s/^step,/stop,/' "$tmp/T/steps.csv" > "$tmp/header/steps.csv"
  head -1 "$tmp/T/steps.csv" > "$tmp/rows/steps.csv"
  check 2 "trunc/steps.csv:[0-9]*: the last line has no line end" "$umbra" report "$tmp/trunc"
  check 2 "short/steps.csv:6: 12 fields, the header has 16" "$umbra" report "$tmp/short"
  check 2 "nan/steps.csv:8: column 'ego_x' is not a number: 'abc'" "$umbra" report "$tmp/nan"
  check 2 "order/steps.csv:5: steps must increase" "$umbra" report "$tmp/order"
  check 2 "nojson/summary.json: no such file" "$umbra" report "$tmp/nojson"
  check 2 "badjson/summary.json:[0-9]*: not valid JSON" "$umbra" report "$tmp/badjson"
  check 2 "array/summary.json:1: not a JSON object" "$umbra" report "$tmp/array"
  check 2 "header/steps.csv:1: the header has no 'step' column" "$umbra" report "$tmp/header"
  check 2 "rows/steps.csv:1: no rows after the header" "$umbra" report "$tmp/rows"
  for d in trunc short nan order nojson badjson array header rows; do
    [ -e "$tmp/$d/report.html" ] && { echo "FAIL: $d: report.html written from unusable input"; fail=1; }
  done
  # A usable directory: one page, self-contained (no external script, style
  # or image; frames relative), small.
  check 0 "wrote $tmp/T/report.html" "$umbra" report "$tmp/T"
  grep -Eqi '(src|href)="(https?:)?//' "$tmp/T/report.html" && { echo "FAIL: report.html loads from the network"; fail=1; }
  grep -q '<script src\|<link ' "$tmp/T/report.html" && { echo "FAIL: report.html has external scripts or styles"; fail=1; }
  grep -q '"frames/step_0039.png"' "$tmp/T/report.html" || { echo "FAIL: frames not referenced relatively"; fail=1; }
  [ "$(wc -c < "$tmp/T/report.html")" -lt 200000 ] || { echo "FAIL: report.html is $(wc -c < "$tmp/T/report.html") bytes"; fail=1; }
  ls -a "$tmp/T" | grep -q 'tmp-' && { echo "FAIL: a temporary file is left"; fail=1; }
  # A drive's directory (other columns, no occluded area).
  check 0 "wrote" "$umbra" drive --steps 20 --out "$tmp/D"
  check 0 "wrote $tmp/D/report.html" "$umbra" report "$tmp/D"
}

# chrome ARGS... URL: headless Chromium with its own profile; stderr in $tmp/chrome.err.
chrome() {
  timeout 90 "$browser" --headless --no-sandbox --disable-gpu --no-first-run --disable-extensions \
    --user-data-dir="$tmp/profile" --enable-logging=stderr --v=0 --hide-scrollbars "$@" 2>"$tmp/chrome.err"
}
# dom URL: the page's DOM after load into $tmp/dom.html; fails on console messages or page errors.
dom() {
  chrome --dump-dom "$1" > "$tmp/dom.html"
  if grep -a ':CONSOLE' "$tmp/chrome.err"; then echo "FAIL: console messages on $1"; fail=1; fi
  grep -q '<body[^>]* data-ready="1"' "$tmp/dom.html" || { echo "FAIL: the page's script did not finish on $1"; grep -a -m3 'errors' "$tmp/dom.html"; fail=1; }
  grep -q 'id="errors"[^>]*data-count' "$tmp/dom.html" && { echo "FAIL: page errors on $1:"; grep -a -A3 'id="errors"' "$tmp/dom.html"; fail=1; }
  return 0
}
frame_src() { grep -o '<img id="frame"[^>]*>' "$tmp/dom.html" | grep -o 'src="[^"]*"'; }
cursors() { grep -o '<line [^>]*class="cursor"[^>]*>' "$tmp/dom.html"; }
cursor_x() { cursors | head -1 | grep -o 'x1="[^"]*"'; }

mode_page() {
  browser=$(command -v chromium || command -v chromium-browser || true)
  [ -n "$browser" ] || need chromium
  run_dir
  check 0 "wrote" "$umbra" report "$tmp/T"
  local url="file://$tmp/T/report.html"
  dom "$url"
  [ "$(frame_src)" = 'src="frames/step_0000.png"' ] || { echo "FAIL: first frame: $(frame_src)"; fail=1; }
  [ "$(cursors | wc -l)" = 4 ] || { echo "FAIL: $(cursors | wc -l) cursors, want 4 curves"; fail=1; }
  grep -q 'memoryless' "$tmp/dom.html" || { echo "FAIL: no memoryless curve"; fail=1; }
  grep -q '<th>sensor_range_m</th>' "$tmp/dom.html" || { echo "FAIL: parameters table"; fail=1; }
  # The step from the URL: the frame and every cursor follow it.
  dom "$url#step=10"; local f10 x10; f10=$(frame_src); x10=$(cursor_x)
  [ "$f10" = 'src="frames/step_0010.png"' ] || { echo "FAIL: #step=10 shows $f10"; fail=1; }
  [ "$(cursors | grep -c 'data-step="10"')" = 4 ] || { echo "FAIL: #step=10 cursors: $(cursors)"; fail=1; }
  dom "$url?step=30"; local x30; x30=$(cursor_x)
  [ "$(frame_src)" = 'src="frames/step_0030.png"' ] || { echo "FAIL: ?step=30 shows $(frame_src)"; fail=1; }
  [ "$(cursors | grep -c 'data-step="30"')" = 4 ] || { echo "FAIL: ?step=30 cursors: $(cursors)"; fail=1; }
  [ -n "$x10" ] && [ "$x10" != "$x30" ] || { echo "FAIL: the cursor did not move ($x10, $x30)"; fail=1; }
  dom "$url#step=99999"
  [ "$(frame_src)" = 'src="frames/step_0039.png"' ] || { echo "FAIL: #step beyond the run: $(frame_src)"; fail=1; }
  # Keys, the slider and a click on a curve, driven from a page that holds
  # the report in a frame (file: pages may script each other with
  # --allow-file-access-from-files).
  cat > "$tmp/drive.html" <<EOF
<!DOCTYPE html><html><body><pre id="out"></pre>
<iframe id="f" width="1400" height="1000" src="$url#step=10"></iframe>
<script>
const f = document.getElementById('f'), out = [];
f.addEventListener('load', () => {
  try {
    const d = f.contentDocument, w = f.contentWindow;
    const state = (what) => out.push(what + ' ' + d.body.getAttribute('data-step') + ' ' +
        d.getElementById('frame').getAttribute('src') + ' ' + d.querySelector('line.cursor').getAttribute('data-step'));
    const key = (k) => { d.dispatchEvent(new w.KeyboardEvent('keydown', {key: k, bubbles: true})); state(k); };
    state('start'); key('ArrowRight'); key('ArrowRight'); key('ArrowLeft'); key('PageUp'); key('End'); key('Home');
    const s = d.getElementById('slider');
    s.value = '25'; s.dispatchEvent(new w.Event('input', {bubbles: true})); state('slider');
    const hit = d.querySelector('svg.plot rect.hit'), r = hit.getBoundingClientRect();
    hit.dispatchEvent(new w.PointerEvent('pointerdown', {clientX: r.left + 0.75 * r.width, clientY: r.top + 20, bubbles: true}));
    state('click');
  } catch (e) { out.push('error ' + e); }
  document.getElementById('out').textContent = out.join('\n');
});
</script></body></html>
EOF
  chrome --allow-file-access-from-files --dump-dom "file://$tmp/drive.html" > "$tmp/drive_dom.html"
  local want
  want=$(printf '%s\n' 'start 10 frames/step_0010.png 10' 'ArrowRight 11 frames/step_0011.png 11' \
    'ArrowRight 12 frames/step_0012.png 12' 'ArrowLeft 11 frames/step_0011.png 11' \
    'PageUp 21 frames/step_0021.png 21' 'End 39 frames/step_0039.png 39' 'Home 0 frames/step_0000.png 0' \
    'slider 25 frames/step_0025.png 25' 'click 29 frames/step_0029.png 29')
  local got; got=$(sed -n '/<pre id="out">/,/<\/pre>/p' "$tmp/drive_dom.html" | sed 's/.*<pre id="out">//; s/<\/pre>.*//')
  [ "$got" = "$want" ] || { echo "FAIL: keys, slider and click:"; echo "$got"; echo "want:"; echo "$want"; fail=1; }
  # Two screenshots at different steps differ (the frame, the cursors).
  chrome --window-size=1400,1000 --screenshot="$tmp/shot_5.png" "$url#step=5" >/dev/null
  chrome --window-size=1400,1000 --screenshot="$tmp/shot_30.png" "$url#step=30" >/dev/null
  [ -s "$tmp/shot_5.png" ] && [ -s "$tmp/shot_30.png" ] || { echo "FAIL: no screenshots"; fail=1; }
  cmp -s "$tmp/shot_5.png" "$tmp/shot_30.png" && { echo "FAIL: the screenshots at steps 5 and 30 are the same"; fail=1; }
  [ -n "${UMBRA_REPORT_SHOTS:-}" ] && cp "$tmp"/shot_*.png "$UMBRA_REPORT_SHOTS"/
  escaping "$url"
}

# Strings from the files are text: a scenario, a summary key and value, a
# column name and a frame's file name that would run script if they were
# markup. Each payload marks <html data-pwned=...> when it runs.
escaping() {
  cp -r "$tmp/T" "$tmp/X"
  local mark="document.documentElement.setAttribute('data-pwned'"
  cat > "$tmp/X/summary.json" <<EOF
{
  "scenario": "<script>document.title='PWNED';$mark,'1')</script>",
  "author": "\"><img src=x onerror=\"$mark,'2')\">",
  "</script><script>$mark,'3')</script>": "<!-- \u2028 \u2029 &amp; ]]>",
  "nested": {"list": ["<b>bold</b>", 1, null]},
  "steps": 40
}
EOF
  { head -1 "$tmp/T/steps.csv" | tr -d '\n'; printf ',"<img src=x onerror=""%s,\x274\x27)"">"\n' "$mark"
    tail -n +2 "$tmp/T/steps.csv" | sed 's/$/,1/'; } > "$tmp/X/steps.csv"
  touch "$tmp/X/frames/<img src=x onerror=alert(5)>.png" "$tmp/X/frames/step_0001.png\"><img src=x>.png"
  check 0 "wrote" "$umbra" report "$tmp/X"
  dom "file://$tmp/X/report.html#step=3"
  grep -o '<html[^>]*>' "$tmp/dom.html" | grep -q 'data-pwned' && { echo "FAIL: a payload ran"; grep -o '<html[^>]*>' "$tmp/dom.html"; fail=1; }
  grep -q '<title>PWNED' "$tmp/dom.html" && { echo "FAIL: the title payload ran"; fail=1; }
  [ "$(grep -o '<img ' "$tmp/dom.html" | wc -l)" = 1 ] || { echo "FAIL: an <img> element was injected"; grep -o '<img[^>]*>' "$tmp/dom.html"; fail=1; }
  [ "$(frame_src)" = 'src="frames/step_0003.png"' ] || { echo "FAIL: escaping page frame: $(frame_src)"; fail=1; }
  local t
  for t in "<p class=\"scenario\">&lt;script&gt;document.title='PWNED';" '<th>author</th>' \
           "\"&gt;&lt;img src=x onerror=\"$mark,'2')\"&gt;</td>" "<th>&lt;/script&gt;&lt;script&gt;$mark,'3')" \
           "<th>&lt;img src=x onerror=\"$mark,'4')\"&gt;</th>" '&lt;!-- '; do
    grep -qF -- "$t" "$tmp/dom.html" || { echo "FAIL: not shown as text: $t"; fail=1; }
  done
}

mode_video() {
  need ffmpeg
  need ffprobe
  run_dir
  check 0 "wrote $tmp/T/run.mp4" "$umbra" report "$tmp/T" --video "$tmp/T/run.mp4"
  probe() {
    ffprobe -v error -count_frames -select_streams v:0 \
      -show_entries stream=codec_name,pix_fmt,nb_read_frames,width,height -of default=nw=1 "$1"
  }
  probe "$tmp/T/run.mp4" > "$tmp/probe" 2>&1
  grep -qx 'codec_name=h264' "$tmp/probe" && grep -qx 'pix_fmt=yuv420p' "$tmp/probe" &&
    grep -qx "nb_read_frames=$(ls "$tmp/T/frames"/step_*.png | wc -l)" "$tmp/probe" || { echo "FAIL: video:"; cat "$tmp/probe"; fail=1; }
  awk -F= '($1 == "width" || $1 == "height") && $2 % 2 { exit 1 }' "$tmp/probe" || { echo "FAIL: odd dimensions"; fail=1; }
  # Gaps in the numbers (a module every 3rd step): every frame once, at real time.
  check 0 "wrote" "$umbra" run --out "$tmp/K" --frames --steps 30 --cadence 3
  check 0 "10/3\|3.33333 frames per second" "$umbra" report "$tmp/K" --video "$tmp/K/k.mp4"
  probe "$tmp/K/k.mp4" > "$tmp/probe" 2>&1
  grep -qx "nb_read_frames=$(ls "$tmp/K/frames"/step_*.png | wc -l)" "$tmp/probe" || { echo "FAIL: video of frames with gaps:"; cat "$tmp/probe"; fail=1; }
  check 0 "wrote $tmp/T/fast.mp4 (25 frames" "$umbra" report "$tmp/T" --video "$tmp/T/fast.mp4" --fps 25
  # Without ffmpeg on PATH: exit 2 and the message, no file.
  mkdir -p "$tmp/nopath"
  check 2 "error: $tmp/T/none.mp4: --video needs ffmpeg: apt-get install ffmpeg" env PATH="$tmp/nopath" "$umbra" report "$tmp/T" --video "$tmp/T/none.mp4"
  [ -e "$tmp/T/none.mp4" ] && { echo "FAIL: a video without ffmpeg"; fail=1; }
  # No frames; a frame that is not a PNG; one that does not decode: exit 2, nothing partial.
  check 0 "wrote" "$umbra" run --out "$tmp/N" --steps 3
  check 2 "N/frames: no frames" "$umbra" report "$tmp/N" --video "$tmp/N/n.mp4"
  cp -r "$tmp/T" "$tmp/B" && echo garbage > "$tmp/B/frames/step_0007.png"
  check 2 "B/frames/step_0007.png: not a PNG file" "$umbra" report "$tmp/B" --video "$tmp/B/b.mp4"
  head -c 3000 "$tmp/T/frames/step_0008.png" > "$tmp/B/frames/step_0007.png"
  check 2 "B/b.mp4: ffmpeg failed" "$umbra" report "$tmp/B" --video "$tmp/B/b.mp4"
  [ -e "$tmp/B/b.mp4" ] && { echo "FAIL: a partial video"; fail=1; }
  ls -a "$tmp/B" "$tmp/T" | grep -q 'tmp-' && { echo "FAIL: a temporary file is left"; fail=1; }
}

case "$mode" in
  input) mode_input ;;
  page) mode_page ;;
  video) mode_video ;;
  *) echo "usage: cli_report.sh UMBRA SOURCE_DIR input|page|video [REQUIRED]"; exit 1 ;;
esac
exit $fail

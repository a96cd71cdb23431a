#!/usr/bin/env bash
# cmake --install into a temporary prefix, then the installed jointrigd, started without
# --web-dir from another folder, serves the installed dashboard (<exe>/../share/jointrig/web);
# and it refuses, naming the file, once a module of that dashboard is removed.
#   tests/install_test.sh BUILD_DIR
set -euo pipefail
build=$1
tmp=$(mktemp -d)
pid=""
cleanup() {
  [ -n "$pid" ] && kill "$pid" 2>/dev/null && wait "$pid" 2>/dev/null
  rm -rf "$tmp"
}
trap cleanup EXIT
fail() { echo "install_test: $*" >&2; [ -f "$tmp/d.log" ] && cat "$tmp/d.log" >&2; exit 1; }

cmake --install "$build" --prefix "$tmp/prefix" >"$tmp/install.log" || { cat "$tmp/install.log" >&2; fail "cmake --install failed"; }
p=$tmp/prefix
for f in bin/jointrig bin/jointrigd share/jointrig/profiles/default.toml share/jointrig/plans/step.json \
         share/jointrig/web/static/index.html share/jointrig/web/static/js/app.js \
         share/jointrig/web/node_modules/uplot/dist/uPlot.esm.js share/jointrig/web/node_modules/uplot/dist/uPlot.min.css; do
  [ -f "$p/$f" ] || fail "$f is not installed"
done
"$p/bin/jointrig" --help >/dev/null || fail "the installed jointrig does not run"

cd /  # nothing relative to the build or source tree
"$p/bin/jointrigd" --db "$tmp/lab.db" --http 127.0.0.1:0 --auth none --pace fast >"$tmp/d.log" 2>&1 &
pid=$!
port=""
for _ in $(seq 1 200); do
  port=$(sed -n 's|.*listening on http://127\.0\.0\.1:\([0-9]*\)/.*|\1|p' "$tmp/d.log")
  [ -n "$port" ] && break
  kill -0 "$pid" 2>/dev/null || fail "the installed jointrigd exited"
  sleep 0.05
done
[ -n "$port" ] || fail "the installed jointrigd did not start"
grep -q "dashboard from $p/share/jointrig/web" "$tmp/d.log" || fail "the dashboard is not the installed one"
for path in / /js/app.js /js/pages/run.js /css/app.css; do
  f=${path#/}; [ "$path" = / ] && f=index.html
  curl -sf "http://127.0.0.1:$port$path" -o "$tmp/got" || fail "GET $path failed"
  cmp -s "$tmp/got" "$p/share/jointrig/web/static/$f" || fail "GET $path is not the installed file"
done
curl -sf "http://127.0.0.1:$port/vendor/uplot/uPlot.esm.js" -o "$tmp/got" || fail "GET /vendor/uplot/uPlot.esm.js failed"
cmp -s "$tmp/got" "$p/share/jointrig/web/node_modules/uplot/dist/uPlot.esm.js" || fail "the vendored uPlot is not the installed one"
kill "$pid"; wait "$pid" 2>/dev/null || true; pid=""

rm "$p/share/jointrig/web/static/js/app.js"
rc=0
timeout -s KILL 20 "$p/bin/jointrigd" --db "$tmp/lab.db" --http 127.0.0.1:0 --auth none >"$tmp/d.log" 2>&1 </dev/null || rc=$?
[ "$rc" = 2 ] || fail "with static/js/app.js removed, the installed jointrigd exited $rc, not 2"
grep -q "lacks static/js/app.js" "$tmp/d.log" || fail "the refusal does not name static/js/app.js"
echo "install_test: installed to $p, dashboard served from share/jointrig/web, a missing module refused"

#!/usr/bin/env bash
# The vantage CLI's contract: one-line errors with a code and a non-zero exit, no partial output
# files, JSON on success. test_cli.sh VANTAGE_BINARY [SHARED_MODELS_DIR]
set -u
vantage=$1
models=${2:-}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
source "$(dirname "$0")/check.sh"
one_error_line() {  # one_error_line CODE FILE
  [ "$(wc -l < "$2")" -eq 1 ] && grep -q "^vantage: error: $1: " "$2"
}

"$vantage" inspect "$work/missing.glb" > /dev/null 2> "$work/err"; rc=$?
check "missing file exits non-zero" test $rc -ne 0
check "missing file: one error line" one_error_line invalid_input "$work/err"

printf 'glTF\002\000\000\000\377\377\000\000' > "$work/truncated.glb"
"$vantage" inspect "$work/truncated.glb" --json "$work/out.json" > /dev/null 2> "$work/err"; rc=$?
check "truncated GLB exits non-zero" test $rc -ne 0
check "truncated GLB: one error line" one_error_line invalid_input "$work/err"
check "no partial output on failure" test ! -e "$work/out.json" -a ! -e "$work/out.json.part"

printf '{"asset":{"version":"2.0"},"buffers":[{"byteLength":4,"uri":"../../etc/passwd"}]}' > "$work/escape.gltf"
"$vantage" inspect "$work/escape.gltf" > /dev/null 2> "$work/err"; rc=$?
check "escaping URI exits non-zero" test $rc -ne 0
check "escaping URI is named" grep -q "etc/passwd" "$work/err"

printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n' > "$work/tri.obj"
"$vantage" inspect "$work/tri.obj" --json "$work/tri.json" 2> "$work/err"; rc=$?
check "valid OBJ succeeds" test $rc -eq 0
check "inspect JSON written" grep -q '"triangles": 1' "$work/tri.json"

# A symbolic link named on the command line is followed: the model is the file it points to,
# with the files beside that file (an OBJ's material library).
mkdir -p "$work/real" "$work/links"
printf 'mtllib tri.mtl\nusemtl red\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n' > "$work/real/tri.obj"
printf 'newmtl red\nKd 1 0 0\n' > "$work/real/tri.mtl"
ln -s "$work/real/tri.obj" "$work/links/linked.obj"
"$vantage" inspect "$work/links/linked.obj" --json "$work/linked.json" 2> "$work/err"; rc=$?
check "a linked model loads" test $rc -eq 0
check "a linked model finds the files beside its target" grep -q '"materials": 1' "$work/linked.json"
check "a linked model's material library is found" bash -c "! grep -q 'was not supplied' '$work/err' '$work/linked.json'"
# The link's name says the format when the target's does not (a content-addressed store).
cp "$work/real/tri.obj" "$work/real/blob"
ln -s "$work/real/blob" "$work/links/named.obj"
"$vantage" inspect "$work/links/named.obj" --json "$work/named.json" 2> "$work/err"; rc=$?
check "a link's extension names the format of a target without one" grep -q '"format": "obj"' "$work/named.json"

printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\n' > "$work/points.obj"
"$vantage" roi "$work/points.obj" --json "$work/roi.json" > /dev/null 2> "$work/err"; rc=$?
check "a point cloud has no regions of interest" one_error_line unprocessable "$work/err"
check "roi exits non-zero without triangles" test $rc -ne 0
"$vantage" thumbnail "$work/points.obj" -o "$work/points" --size 16 --spp 1 2> "$work/err"; rc=$?
check "a point cloud is thumbnailed" test $rc -eq 0
check "its result warns that it is a point cloud" grep -q '"warnings":\["point cloud: 3 points' "$work/points/result.json"
check "its views are written" test -s "$work/points/view-0.png"
printf 'v 1 1 1\nv 1 1 1\n' > "$work/one-place.obj"
"$vantage" thumbnail "$work/one-place.obj" -o "$work/one-place" --size 16 --spp 1 2> "$work/err"; rc=$?
check "points at one place exit non-zero" test $rc -ne 0
check "points at one place: one error line" one_error_line unprocessable "$work/err"

# thumbnail --directions: given cameras instead of the chosen ones (bench/compare_baseline).
"$vantage" thumbnail "$work/points.obj" -o "$work/dirs-bad" --size 16 --spp 1 --directions "1,2" 2> "$work/err"; rc=$?
check "a direction of two numbers exits non-zero" test $rc -ne 0
check "a direction of two numbers: one error line naming the option" one_error_line invalid_input "$work/err"
check "... naming the option" grep -q -- "--directions" "$work/err"
"$vantage" thumbnail "$work/points.obj" -o "$work/dirs-many" --size 16 --spp 1 --views 1 --directions "0,0,1;1,0,0" 2> "$work/err"; rc=$?
check "more directions than views: one error line" one_error_line invalid_input "$work/err"
check "no output folder's result on failure" test ! -e "$work/dirs-many/result.json"
"$vantage" thumbnail "$work/points.obj" -o "$work/dirs" --size 16 --spp 1 --directions "0,0,2;1,0,0" 2> "$work/err"; rc=$?
check "given directions succeed" test $rc -eq 0
check "... and are the result's views, normalised" grep -q '"direction":\[0.0,0.0,1.0\].*"direction":\[1.0,0.0,0.0\]' "$work/dirs/result.json"
check "... each written" test -s "$work/dirs/view-1.png"
# thumbnail --up: the request's up, as the service's `up` parameter.
"$vantage" thumbnail "$work/tri.obj" -o "$work/up" --size 16 --spp 1 --up -z 2> "$work/err"; rc=$?
check "thumbnail --up succeeds" test $rc -eq 0
check "... and its up is the request's" grep -q '"up":\[0.0,0.0,-1.0\],"up_estimate":{[^}]*"source":"request"' "$work/up/result.json"
"$vantage" thumbnail "$work/tri.obj" -o "$work/up-bad" --size 16 --spp 1 --up w 2> "$work/err"; rc=$?
check "thumbnail --up w: one error line" one_error_line bad_option "$work/err"

"$vantage" roi "$work/tri.obj" --working-vertices 10 > /dev/null 2> "$work/err"; rc=$?
check "bad option exits non-zero" test $rc -ne 0
check "bad option: one error line" one_error_line bad_option "$work/err"

# The mesh formats: detected by content (a PLY named .stl is a PLY), hostile files one error line.
printf 'ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n' > "$work/tri.stl"
"$vantage" inspect "$work/tri.stl" --json "$work/tri-ply.json" 2> "$work/err"; rc=$?
check "a PLY named .stl loads" test $rc -eq 0
check "inspect reports the format by content" grep -q '"format": "ply"' "$work/tri-ply.json"
printf 'OFF\n3 1 0\n0 0 0\n1 0 0\n' > "$work/truncated.off"
"$vantage" inspect "$work/truncated.off" > /dev/null 2> "$work/err"; rc=$?
check "truncated OFF exits non-zero" test $rc -ne 0
check "truncated OFF: one error line" one_error_line invalid_input "$work/err"
{ head -c 80 /dev/zero; printf '\000\000\000\200'; head -c 50 /dev/zero; } > "$work/claims.stl"
"$vantage" inspect "$work/claims.stl" > /dev/null 2> "$work/err"; rc=$?
check "binary STL claiming 2^31 triangles exits non-zero" test $rc -ne 0
check "binary STL claiming 2^31 triangles: one error line" one_error_line invalid_input "$work/err"

if [ -n "$models" ] && [ -f "$models/npm-bunny/bunny.obj" ]; then
  "$vantage" roi "$models/npm-bunny/bunny.obj" --json "$work/bunny.json" --ply "$work/bunny.ply" --working-vertices 500 2> "$work/err"; rc=$?
  check "roi on the bunny succeeds" test $rc -eq 0
  check "roi JSON has interest" grep -q '"interest":' "$work/bunny.json"
  check "PLY header" grep -aq "property float interest" "$work/bunny.ply"
  "$vantage" inspect "$work/bunny.ply" --json "$work/bunny-ply.json" 2> "$work/err"; rc=$?
  check "roi's PLY reads back" test $rc -eq 0
  check "roi's PLY is a PLY" grep -q '"format": "ply"' "$work/bunny-ply.json"
  "$vantage" views "$models/npm-bunny/bunny.obj" --json "$work/views.json" --working-vertices 500 --max-views 2 2> "$work/err"; rc=$?
  check "views on the bunny succeeds" test $rc -eq 0
  check "views JSON has views" grep -q '"azimuth_deg"' "$work/views.json"
  check "views JSON has symmetry planes" grep -q '"symmetry_planes"' "$work/views.json"
  "$vantage" views "$models/npm-bunny/bunny.obj" --min-elevation 100 > /dev/null 2> "$work/err"; rc=$?
  check "views: bad elevation exits non-zero" test $rc -ne 0
  check "views: bad elevation, one error line" one_error_line bad_option "$work/err"
  # An untextured model: thumbnail decodes textures at the output's resolution, render whole.
  bunny="$models/npm-bunny/bunny.obj"
  if [ -f "$bunny" ]; then
    "$vantage" thumbnail "$bunny" -o "$work/given" --size 32 --spp 2 --views 2 --directions "0.3,0.4,1" 2> "$work/err"; rc=$?
    "$vantage" render "$bunny" -o "$work/given-render.png" --dir 0.3,0.4,1 --size 32 --spp 2 2> "$work/err"
    check "thumbnail --directions renders the camera that render --dir does (the same bytes)" cmp -s "$work/given/view-0.png" "$work/given-render.png"
    check "... and only that one" test ! -e "$work/given/view-1.png"
  fi
else
  echo "shared models absent: roi on a real model skipped"
fi

checks_done

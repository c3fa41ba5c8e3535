#!/usr/bin/env bash
# OpenImageIO only when an image needs it: build/vantage is not linked to it, a PNG- or
# JPEG-textured model with PNG or JPEG output never loads it (the dynamic loader's own record,
# LD_DEBUG=files), and WebP output loads libvantage_oiio.so and writes a WebP.
# test_startup.sh VANTAGE_BINARY [SHARED_MODELS_DIR]
set -u
vantage=$1
models=${2:-}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
source "$(dirname "$0")/check.sh"
not_linked() { ! readelf -d "$vantage" | grep NEEDED | grep -q -i openimageio; }
loads() { grep -q "file=.*$1" "$2"; }
no_load() { ! loads "$1" "$2"; }

check "vantage is not linked to OpenImageIO" not_linked
LD_DEBUG=files "$vantage" config > /dev/null 2> "$work/config.ld"
check "config loads no OpenImageIO" no_load libOpenImageIO "$work/config.ld"

if [ -z "$models" ] || [ ! -d "$models" ]; then
  echo "skipping the thumbnails: no shared models"
else
  duck=$models/gltf-sample-assets/Duck/glTF-Binary/Duck.glb  # a PNG texture
  helmet=$models/gltf-sample-assets/DamagedHelmet/glTF-Binary/DamagedHelmet.glb  # five JPEG textures
  for f in png jpeg; do
    LD_DEBUG=files "$vantage" thumbnail "$duck" -o "$work/duck-$f" --size 24 --spp 1 --views 1 --format $f 2> "$work/duck-$f.ld" > /dev/null
    check "Duck to $f succeeds" test -s "$work/duck-$f/result.json"
    check "Duck to $f loads no module" no_load libvantage_oiio "$work/duck-$f.ld"
    check "Duck to $f loads no OpenImageIO" no_load libOpenImageIO "$work/duck-$f.ld"
  done
  LD_DEBUG=files "$vantage" thumbnail "$helmet" -o "$work/helmet" --size 24 --spp 1 --views 1 2> "$work/helmet.ld" > /dev/null
  check "DamagedHelmet succeeds" test -s "$work/helmet/view-0.png"
  check "its JPEG textures load no OpenImageIO" no_load libOpenImageIO "$work/helmet.ld"
  check "with no texture warning" grep -q '"warnings":\[\]' "$work/helmet/result.json"
  LD_DEBUG=files "$vantage" thumbnail "$duck" -o "$work/duck-webp" --size 24 --spp 1 --views 1 --format webp 2> "$work/duck-webp.ld" > /dev/null
  check "WebP output loads the module" loads libvantage_oiio "$work/duck-webp.ld"
  check "and OpenImageIO" loads libOpenImageIO "$work/duck-webp.ld"
  check "and writes a WebP" test "$(head -c 4 "$work/duck-webp/view-0.webp")$(head -c 12 "$work/duck-webp/view-0.webp" | tail -c 4)" = RIFFWEBP
fi

checks_done

#!/usr/bin/env bash
# Re-creates config/demos/kuka-lwr from the 3-D kinesthetic demonstrations (KUKA LWR 4+) of
# github.com/nbfigueroa/ds-opt at commit cc62dbc12f47a2360e057423540ae5ead08d8c39: fetches
# its eight 3-D .mat files, checks their hashes and runs convert.py. Needs curl, python3 with
# venv and pip, GitHub and PyPI.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
out="${1:-$here/../../config/demos/kuka-lwr}"
commit=cc62dbc12f47a2360e057423540ae5ead08d8c39
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
mkdir "$work/mat"
while read -r sum file; do
    curl -fsSL -o "$work/mat/$file" \
        "https://raw.githubusercontent.com/nbfigueroa/ds-opt/$commit/datasets/$file"
    echo "$sum  $work/mat/$file" | sha256sum --check --quiet
done <<'SUMS'
74bebe9f168498bc92e67f657e09f8bd48c6c5754bb6f2e9e151376d5fa38bbe 3D_Cshape_bottom.mat
d7a23cf1e3e02fe4394b03147af57871b4065654b0a443eea2cc8e533d803f8c 3D_Cshape_top.mat
721d1aa5edfb18b7833666500abe3d89e54e9e373beeab6417e196ac293a43c8 3D-cube-pick.mat
09a8a2b2dbf2229110ebb75e618f8cc985bf787fee3760cbc5f7a776fd31d3db 3D-pick-box.mat
0e9b3bb6284de18ae4624902cc5b677d8ec10f826ba0e081160e197ead6f8492 3D_sink.mat
9ec82e6dfbcb8686fb0617e5978deab4983bef1ef5872a7bd0399fc2987d3c13 3D_viapoint_1.mat
208a7b0cd3da21bd2112ae894a9a76efb88f6fef9a066c0ed49857f3fb5447aa 3D_viapoint_2.mat
4323033979cc530662f642711869e15da50f82596fd39746570ce2f559eeea19 3D_viapoint_3.mat
SUMS
python3 -m venv "$work/venv"
"$work/venv/bin/pip" install --quiet scipy==1.17.1 numpy==2.4.6
"$work/venv/bin/python" "$here/convert.py" "$work/mat" "$out"

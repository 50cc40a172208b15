#!/usr/bin/env bash
# Installs the Debian 12 packages hairgraph needs, then configures and builds it.
#   bash tools/setup.sh            install + build
#   bash tools/setup.sh --run      ... then run the main job on the bundled sample capture
#   bash tools/setup.sh --no-install   build only
set -euo pipefail
cd "$(dirname "$0")/.."

run=0
install=1
for a in "$@"; do
  case "$a" in
    --run) run=1 ;;
    --no-install) install=0 ;;
    -h|--help) sed -n '2,5p' "$0"; exit 0 ;;
    *) echo "setup.sh: unknown option $a" >&2; exit 2 ;;
  esac
done

# The list of ../shared/notes/setup.md, plus the build tools.
packages=(
  build-essential cmake ninja-build pkg-config git clang-format
  libopencv-dev libopenimageio-dev openimageio-tools libopenmesh-dev
  libopenvdb-dev libboost-iostreams-dev libembree-dev libyaml-cpp-dev libtbb-dev libeigen3-dev
  libdlib-dev libblas-dev liblapack-dev libdlib-data
  libgtest-dev libgmock-dev libbenchmark-dev
  libcli11-dev libfmt-dev libspdlog-dev nlohmann-json3-dev libxxhash-dev libzstd-dev zlib1g-dev python3 python3-venv
  libcpp-httplib-dev libpng-dev libjpeg-dev libopenexr-dev
)

if [ "$install" = 1 ]; then
  missing=()
  for p in "${packages[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  if [ "${#missing[@]}" -gt 0 ]; then
    sudo=""
    [ "$(id -u)" = 0 ] || sudo="sudo"
    echo "setup: installing ${missing[*]}"
    export DEBIAN_FRONTEND=noninteractive
    $sudo apt-get update -q
    $sudo apt-get install -y -q "${missing[@]}"
  else
    echo "setup: all packages are installed"
  fi
fi

# The studio's web app: three.js (served to the page, so it works offline) and playwright-core
# for its browser tests, from the lock file.
web=tools/studio/web
if [ "$install" = 1 ] && command -v npm >/dev/null; then
  if [ ! -f $web/node_modules/.package-lock.json ] || [ $web/package-lock.json -nt $web/node_modules/.package-lock.json ]; then
    (cd $web && npm ci --no-audit --no-fund --loglevel=error)
  fi
elif [ "$install" = 1 ]; then
  echo "setup: npm not found: the studio's 3D view and browser tests need 'npm ci' in $web"
fi

# Pixar's USD for Python (PyPI's usd-core, pinned), so the export tests open our .usda with the
# real library; Debian has no USD. Best effort: without it that one test skips.
usd=build/usd-venv
if [ "$install" = 1 ] && ! { [ -x $usd/bin/python ] && $usd/bin/python -c 'import pxr' 2>/dev/null; }; then
  echo "setup: installing usd-core 26.11 into $usd (for the USD export test)"
  { python3 -m venv $usd && $usd/bin/pip install -q --disable-pip-version-check usd-core==26.11; } ||
    echo "setup: could not install usd-core; the USD export test will skip"
fi

jobs="$(nproc)"
# A compiler cache, when there is one, makes rebuilds and extra checkouts cheap.
launcher=()
if command -v ccache >/dev/null; then
  launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
  export CCACHE_BASEDIR="${CCACHE_BASEDIR:-$(cd .. && pwd)}"
fi
[ -f build/build.ninja ] || cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release "${launcher[@]}"
ninja -C build -j "$jobs"
echo "setup: built build/bin/hairgraph"

if [ "$run" = 1 ]; then
  graph=graphs/default.yaml
  [ -f "$graph" ] || graph=tests/graphs/pipeline.yaml
  build/bin/hairgraph run "$graph" --capture samples/bob --out out --report out/report.json
  cat <<EOT
setup: the hair is in out/ (README.md, "What a run writes", says what opens each file):
  out/hair.apx + out/growth_mesh.fbx   NVIDIA HairWorks (FurViewer, Unreal/Unity)
  out/hair.tfx                         AMD TressFX
  out/hair.usda, out/strands.ply       usdview / Blender / MeshLab
  out/pictures/strands/NNN.png         the guides drawn over each photo: look at these first
  out/pictures/masks/NNN.png           each view's mask over its photo
  in a browser:  build/bin/hairgraph studio --capture samples/bob   (then open the URL it prints)
EOT
fi

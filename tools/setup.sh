# Shared by tools/run and tools/test: install the Debian packages that are missing, then configure
# and build the given CMake preset. Sourced, not executed.

HEADSTART_ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
HEADSTART_PACKAGES=(
  cmake ninja-build g++ pkg-config libtinyxml-dev libxml2-dev libboost-dev
  libbullet-dev libeigen3-dev libboost-program-options-dev
  libhdf5-dev hdf5-tools liburdfdom-dev liburdfdom-headers-dev
  libfccp-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  python3 python3-h5py python3-matplotlib python3-numpy python3-pandas libssl-dev dpkg-dev file
  python3-dev pybind11-dev python3-pybind11 python3-pytest
  clang clang-format clang-tidy
  slurm-wlm munge
  nlohmann-json3-dev chromium nodejs
)

headstart_install_missing() {
  local missing=()
  for pkg in "${HEADSTART_PACKAGES[@]}"; do
    dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || missing+=("$pkg")
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  echo "headstart: installing missing Debian packages: ${missing[*]}" >&2
  local sudo=""
  [ "$(id -u)" -ne 0 ] && sudo="sudo"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
}

# The browser tests' driver: puppeteer-core from npm (tests/browser/package-lock.json), installed
# once into a cache folder every checkout reuses (tests/browser/driver.sh says where). npm comes
# with Debian's nodejs as package npm, or inside NodeSource's nodejs.
headstart_install_browser_driver() {
  if ! command -v npm >/dev/null 2>&1; then
    local sudo=""
    [ "$(id -u)" -ne 0 ] && sudo="sudo"
    echo "headstart: installing missing Debian package: npm" >&2
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends npm
  fi
  bash "$HEADSTART_ROOT/tests/browser/driver.sh" install
}

# headstart_build PRESET [TARGET...]
headstart_build() {
  local preset=$1
  shift
  cd "$HEADSTART_ROOT" || return 1
  if [ ! -f "build/$preset/CMakeCache.txt" ]; then
    cmake --preset "$preset" >/dev/null || return 1
  fi
  cmake --build --preset "$preset" --parallel "$(nproc)" "$@"
}

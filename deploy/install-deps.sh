#!/usr/bin/env bash
# Installs every Debian 12 package that granular's build, tests and benchmarks need.
# Idempotent: packages already present are left as they are, so it is safe to run twice.
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config git
  libeigen3-dev          # small dense linear algebra in the engine
  libspdlog-dev          # logging (levels, sinks)
  libgtest-dev libgmock-dev   # unit, physics and integration tests
  libbenchmark-dev       # micro-benchmarks in bench/
  libcli11-dev           # command-line parsing of every executable
  nlohmann-json3-dev     # JSON summaries printed by the demo and the tools
  protobuf-compiler libprotobuf-dev   # proto/: study messages, their JSON form
  libgrpc++-dev protobuf-compiler-grpc  # the gRPC service (server/, worker/, client/)
  libssl-dev             # SHA-256 of canonical run parameters (OpenSSL's libcrypto)
  openssl                # tests: a throw-away TLS certificate for the secure-service test
  libsqlite3-dev         # db/: the server's embedded study queue and results
  libhdf5-dev hdf5-tools # archive/: run archives (HDF5 1.10); h5dump checks them in tests
  libtinyxml2-dev        # tests: the SVG pictures are parsed as XML
  libcpp-httplib-dev     # HTTP: the server's metrics endpoint (/metrics) and granular-dashboard
  chromium fonts-dejavu-core  # tests: the dashboard's pages in a real browser, headless
  clang libclang-rt-14-dev  # deploy/fuzz.sh: libFuzzer targets under the sanitizers
  clang-format           # the committed .clang-format
  python3-grpcio python3-protobuf  # clients/python: the Python client (granular_client)
  python3-setuptools python3-wheel python3-venv  # clients/python: pip-installable; its tests install it
  python3-pytest         # tests: the Python client's tests
  python3-pandas         # clients/python: results and series as DataFrames (optional there)
  python3-matplotlib     # docs/examples/qp_vs_size_span.py, the Python client's plotting example
  python3-vtk9           # tests: VTK files written by `granular-worker export` are read back
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ "${#missing[@]}" -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages already installed"
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
echo "install-deps: installing ${missing[*]}"
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"

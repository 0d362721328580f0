#!/usr/bin/env bash
# Build and run the Pinocchio C++ baseline for `armctl bench dynamics --robot puma560`.
# Needs: python3 with `pip install pin` (Pinocchio 4.x headers and libs under cmeel.prefix)
# and Eigen 3.4 headers (Debian: apt-get install libeigen3-dev).
set -euo pipefail
PY=${PYTHON:-python3}
PREFIX=$("$PY" -c 'import cmeel, os; print(os.path.join(os.path.dirname(cmeel.__file__), "..", "cmeel.prefix"))' 2>/dev/null \
  || "$PY" -c 'import site; print(site.getsitepackages()[0] + "/cmeel.prefix")')
OUT=${TMPDIR:-/tmp}/pinocchio_puma560
g++ -O3 -DNDEBUG -std=c++17 -DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30 -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS -DBOOST_FUSION_INVOKE_MAX_ARITY=12 -I"$PREFIX/include" -I/usr/include/eigen3 \
  "$(dirname "$0")/pinocchio_puma560.cpp" -o "$OUT" \
  -L"$PREFIX/lib" -lpinocchio_default -Wl,-rpath,"$PREFIX/lib"
"$OUT"

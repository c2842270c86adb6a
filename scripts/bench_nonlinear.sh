#!/usr/bin/env bash
# Issue 21's speed figure, side by side in one run: the lab's nonlinear 5 s full-car bump
# (`suspension-lab bench full-car --physics nonlinear --road ROAD --t-end 5`, in-process, median)
# and the SciPy script a student would write (scripts/scipy_nonlinear_peer.py: solve_ivp RK45,
# rtol 1e-8, samples every ms), three rounds interleaved, with the ratio SciPy / lab.
#
#   scripts/bench_nonlinear.sh            # builds the release binary if it is missing
#   LAB=path/to/suspension-lab scripts/bench_nonlinear.sh
#
# Needs python3 with numpy and scipy (pip install numpy scipy). Without `bench --physics`
# (an older binary) it says so and falls back to the criterion bench for the lab's figure:
# cargo bench --bench nonlinear.
set -euo pipefail
cd "$(dirname "$0")/.."
ROAD="bump:height=0.05,length=0.5,speed=10,at=0.5"
LAB="${LAB:-target/release/suspension-lab}"
if [ ! -x "$LAB" ]; then
    echo "building $LAB (cargo build --release)" >&2
    cargo build --release --quiet
fi
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//'), load $(cut -d' ' -f1-3 /proc/loadavg)"
if "$LAB" bench full-car --physics nonlinear --road "$ROAD" --t-end 5 --json >/dev/null 2>&1; then
    python3 scripts/scipy_nonlinear_peer.py --lab "$LAB"
else
    echo "note: $LAB has no 'bench --physics nonlinear'; the lab's figure from criterion instead" >&2
    python3 scripts/scipy_nonlinear_peer.py
    cargo bench --bench nonlinear -- full-car_bump_5s 2>/dev/null | grep -A1 "full-car_bump_5s"
fi

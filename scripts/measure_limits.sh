#!/bin/sh
# The rows of docs/limits.md's table: each command at its documented edge, with its exit
# code, wall time (s) and peak RSS (KiB) from /usr/bin/time; stdout to /dev/null.
B=${1:?usage: scripts/measure_limits.sh BINARY (e.g. target/release/suspension-lab)}
export SUSPENSION_LAB_PROGRESS=${TMPDIR:-/tmp}/measure-limits-none.json
m() { label="$1"; shift; /usr/bin/time -f "%e %M" "$B" "$@" > /dev/null 2> ${TMPDIR:-/tmp}/measure-limits-err; r=$?; echo "$label | rc $r | $(tail -1 ${TMPDIR:-/tmp}/measure-limits-err)"; }
for meth in exact rk4 rk45 euler; do
  m "quarter 1999999 $meth json" simulate quarter-car --dt 2.5e-6 --t-end 4.999995 --method $meth --road step:height=0.05 --json
done
m "quarter 1999999 exact csv" simulate quarter-car --dt 2.5e-6 --t-end 4.999995 --road step:height=0.05 --csv
m "quarter 1999999 exact text" simulate quarter-car --dt 2.5e-6 --t-end 4.999995 --road step:height=0.05
m "quarter 1999999 random exact json" simulate quarter-car --dt 2.5e-6 --t-end 4.999995 --road random:class=C,speed=20,seed=1 --json
for meth in exact rk4 rk45 euler; do
  m "full 657930 $meth json" simulate full-car --dt 1e-5 --t-end 6.57929 --method $meth --road random:class=C,speed=20,seed=1 --json
done
m "full 657930 exact csv" simulate full-car --dt 1e-5 --t-end 6.57929 --road random:class=C,speed=20,seed=1 --csv
m "full 657932 refused" simulate full-car --dt 1e-5 --t-end 6.5794 --json
m "compare quarter 1048001 pid" compare quarter-car --dt 5e-6 --t-end 5.24 --road step:height=0.05 --controller pid:output=body,kp=1000,ki=0,kd=100
for s in 1e5 1e6 1e9; do
  m "random speed=$s t_end 5 dt 0.01" simulate quarter-car --road random:class=C,speed=$s,seed=1 --t-end 5 --dt 0.01 --json
done

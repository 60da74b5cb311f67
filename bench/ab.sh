#!/bin/bash
# Alternates two satdem_bench binaries on one thread and prints the medians of their CPU time per
# step and the median of the per-pair ratios B/A (the A/B figures of bench/RESULTS.md, session 3).
# ab.sh A B N LAW : alternate A and B N times, print median us/step and median ratio B/A
A=$1; B=$2; N=${3:-6}; LAW=${4:-saturated}; S=${5:-/tmp/satdem_bench_samples/scale_1.satdem}
for i in $(seq $N); do
  a=$(OMP_NUM_THREADS=1 $A --sample $S --steps 1500 --law $LAW | tr ' ' '\n' | grep '^cpu_us_per_step' | cut -d= -f2)
  b=$(OMP_NUM_THREADS=1 $B --sample $S --steps 1500 --law $LAW | tr ' ' '\n' | grep '^cpu_us_per_step' | cut -d= -f2)
  echo "$a $b"
done | python3 -c "
import sys,statistics as st
r=[tuple(map(float,l.split())) for l in sys.stdin]
a=[x for x,_ in r]; b=[y for _,y in r]
print('A', st.median(a), 'B', st.median(b), 'B/A median', round(st.median([y/x for x,y in r]),3), 'min', min(a), min(b))"

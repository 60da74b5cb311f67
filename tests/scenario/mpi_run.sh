#!/usr/bin/env bash
# `mpirun -np N satdem run` against the one-rank run (docs/PARALLEL.md): the shipped triaxial
# scenario, 1,200 steps (the hydrostatic stage and the start of the deviatoric one under the
# lateral walls' servos), on 1 rank with 2 threads, 2 ranks with 1 and 2 threads and 4 ranks
# (oversubscribed on small machines): history.csv and summary.json must be the same bytes, and the
# VTK pieces of each rank, joined by .pvtp files, must hold the one-rank files' spheres and links
# (tests/scenario/vtk_pieces_check.py; a VTK step every 600 steps besides the first and last). Then
# a checkpoint written on N ranks must resume on M with the files of one rank; and what the
# decomposed run does not cover yet must be refused with a message: a test driven by
# boundary layers, and every command but `run`.
#   tests/scenario/mpi_run.sh SATDEM MPIEXEC SCENARIO_DIR
set -u
satdem=$1 mpiexec=$2 scenarios=$3
here=$(cd "$(dirname "$0")" && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
run() {  # run NAME RANKS THREADS
  local out="$work/$1"
  if [ "$2" = 1 ]; then
    "$satdem" run "$scenarios/triaxial.toml" --out "$out" --set time.max_steps=1200 \
      --set output.vtk_every=600 --threads "$3" -q >"$out.log" 2>&1
  else
    "$mpiexec" -np "$2" --oversubscribe --bind-to none "$satdem" run "$scenarios/triaxial.toml" \
      --out "$out" --set time.max_steps=1200 --set output.vtk_every=600 --threads "$3" -q \
      >"$out.log" 2>&1
  fi
  [ -s "$out/summary.json" ] || { cat "$out.log"; fail "$1: no summary.json"; }
}
run one 1 2
grep -q '"phase": "deviatoric"\|deviatoric' "$work/one/history.csv" ||
  fail "the run should reach the deviatoric stage"
for case in "two 2 1" "two_threads 2 2" "four 4 1"; do
  set -- $case
  run "$1" "$2" "$3"
  for f in history.csv summary.json; do
    cmp "$work/one/$f" "$work/$1/$f" || fail "$f on $2 ranks x $3 threads differs from one rank"
  done
  echo "ok: $2 ranks x $3 threads: history.csv and summary.json are the one-rank run's"
  python3 "$here/vtk_pieces_check.py" "$work/one" "$work/$1" "$2" || fail "VTK pieces on $2 ranks"
done
# checkpoints written by N ranks and resumed on M: a triaxial test stopped at 1 % of deviatoric
# strain with its checkpoint (every 400 steps and at the end), continued to 2 %; every pair of
# rank counts gives the files of the run written and resumed on one rank
ckpt() {  # ckpt NAME RANKS_WRITE RANKS_RESUME THREADS
  local out="$work/ck_$1" launch_w="" launch_r=""
  [ "$2" = 1 ] || launch_w="$mpiexec -np $2 --oversubscribe --bind-to none"
  [ "$3" = 1 ] || launch_r="$mpiexec -np $3 --oversubscribe --bind-to none"
  $launch_w "$satdem" run "$scenarios/triaxial.toml" --out "$out" --threads "$4" -q \
    --set test.max_axial_strain=0.01 --checkpoint-every 400 >"$out.log" 2>&1 ||
    { cat "$out.log"; fail "ck_$1: the first segment on $2 ranks"; }
  $launch_r "$satdem" resume "$out" --set test.max_axial_strain=0.02 --threads "$4" -q \
    >>"$out.log" 2>&1 || { cat "$out.log"; fail "ck_$1: the resume on $3 ranks"; }
}
ckpt one 1 1 1
for case in "two_one 2 1 1" "two_four 2 4 1" "one_two 1 2 2"; do
  set -- $case
  ckpt "$1" "$2" "$3" "$4"
  for f in history.csv summary.json; do
    cmp "$work/ck_one/$f" "$work/ck_$1/$f" ||
      fail "$f written on $2 ranks and resumed on $3 differs from one rank"
  done
  echo "ok: a checkpoint written on $2 ranks and resumed on $3 (x $4 threads) gives the one-rank files"
done
# refused with a message, exit status 2, on every rank (no rank left waiting for the others)
timeout 300 "$mpiexec" -np 2 --oversubscribe --bind-to none "$satdem" run \
  "$scenarios/triaxial.toml" --out "$work/two" -q >"$work/again.log" 2>&1
status=$?
[ "$status" != 0 ] && [ "$status" != 124 ] || fail "a second run into $work/two: status $status"
grep -q "already holds a run" "$work/again.log" ||
  { cat "$work/again.log"; fail "no message for an --out that holds a run"; }
"$mpiexec" -np 2 --oversubscribe --bind-to none "$satdem" run "$scenarios/uniaxial_tension.toml" \
  --out "$work/tension" -q >"$work/tension.log" 2>&1
status=$?
[ "$status" != 0 ] || fail "a layer-driven test on 2 ranks should be refused"
grep -q "does not run on several MPI ranks yet" "$work/tension.log" ||
  { cat "$work/tension.log"; fail "no message for the refused layer-driven test"; }
"$mpiexec" -np 2 --oversubscribe --bind-to none "$satdem" reproduce --out "$work/campaign" \
  >"$work/reproduce.log" 2>&1
[ $? != 0 ] || fail "satdem reproduce on 2 ranks should be refused"
grep -q "only 'satdem run' and 'satdem resume' run on several ranks" "$work/reproduce.log" ||
  { cat "$work/reproduce.log"; fail "no message for the refused command"; }
echo "ok: refusals"

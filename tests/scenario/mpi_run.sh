#!/usr/bin/env bash
# `mpirun -np N satdem run` against the one-rank run (docs/PARALLEL.md): the shipped triaxial
# scenario, 1,200 steps (the hydrostatic stage and the start of the deviatoric one under the
# lateral walls' servos), on 1 rank with 2 threads, 2 ranks with 1 and 2 threads and 4 ranks
# (oversubscribed on small machines): history.csv and summary.json must be the same bytes, and the
# VTK pieces of each rank, joined by .pvtp files, must hold the one-rank files' spheres and links
# (tests/scenario/vtk_pieces_check.py; a VTK step every 600 steps besides the first and last). Then
# a checkpoint written on N ranks must resume on M with the files of one rank; and what the
# decomposed run does not cover yet must be refused with a message: every command but `run`,
# `resume` and `reproduce`; the undrained (sample) water runs on 2 ranks with the files of one. The shipped scenarios run the
# recommended model (the per-sphere pore water and the shear-enhanced compaction, whose per-sphere
# fields the ghosts take from their owners); the printed law's variant is checked on 2 ranks too.
#   tests/scenario/mpi_run.sh SATDEM MPIEXEC SCENARIO_DIR
set -u
satdem=$1 mpiexec=$2 scenarios=$3
here=$(cd "$(dirname "$0")" && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
same_runs() {  # same_runs ONE TWO WHAT: every runs/*/summary.json of ONE as in TWO; prints the count
  local count=0 d name
  for d in "$1"/runs/*/; do
    name=$(basename "$d")
    cmp -s "$d/summary.json" "$2/runs/$name/summary.json" ||
      { echo "FAIL: $3 on 2 ranks: runs/$name/summary.json differs" >&2; return 1; }
    count=$((count + 1))
  done
  echo "$count"
}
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
# a test driven by its boundary layers (uniaxial tension, to its end: the peak, the softening and
# the damage localisation gathered from the ranks) on 2 ranks against 1
"$satdem" run "$scenarios/uniaxial_tension.toml" --out "$work/tension_one" --threads 2 -q \
  >"$work/tension_one.log" 2>&1 || { cat "$work/tension_one.log"; fail "tension on one rank"; }
"$mpiexec" -np 2 --oversubscribe --bind-to none "$satdem" run "$scenarios/uniaxial_tension.toml" \
  --out "$work/tension_two" --threads 1 -q >"$work/tension_two.log" 2>&1 ||
  { cat "$work/tension_two.log"; fail "tension on two ranks"; }
grep -q '"localisation"' "$work/tension_one/summary.json" || fail "no localisation in the summary"
for f in history.csv summary.json; do
  cmp "$work/tension_one/$f" "$work/tension_two/$f" || fail "uniaxial tension: $f on 2 ranks differs"
done
echo "ok: uniaxial tension on 2 ranks gives the one-rank files"
# the law as the paper prints it (the variant file beside the scenarios: 12 links per sphere, the
# printed water, no shear-enhanced compaction) on 2 ranks against 1, as the recommended model above
for n in 1 2; do
  launch=""
  [ "$n" = 1 ] || launch="$mpiexec -np $n --oversubscribe --bind-to none"
  $launch "$satdem" run "$scenarios/triaxial.toml" --out "$work/printed$n" --threads 1 -q \
    --variant "$scenarios/variants/printed_law.toml" --set time.max_steps=1200 \
    >"$work/printed$n.log" 2>&1
  [ -s "$work/printed$n/summary.json" ] || { cat "$work/printed$n.log"; fail "printed law on $n"; }
done
for f in history.csv summary.json; do
  cmp "$work/printed1/$f" "$work/printed2/$f" || fail "the printed law's $f on 2 ranks differs"
done
grep -q '"links_per_sphere": 1[12]' "$work/printed1/summary.json" ||
  fail "the printed law's variant should run the 12-link sample"
echo "ok: the printed law on 2 ranks gives the one-rank files"
# the impact test (a 200 x 200 x 60 mm slab, 600 steps: the projectile's contacts, links
# breaking, fragments moving fast enough for new plans every few tens of steps) on 2 ranks against 1
impact="--set sample.size_m=[0.2,0.2,0.06] --set test.duration_s=0.00012 --set output.vtk_every=300"
# shellcheck disable=SC2086
"$satdem" run "$scenarios/impact_slab.toml" --out "$work/impact_one" $impact --threads 2 -q \
  >"$work/impact_one.log" 2>&1 || { cat "$work/impact_one.log"; fail "impact on one rank"; }
# shellcheck disable=SC2086
"$mpiexec" -np 2 --oversubscribe --bind-to none "$satdem" run "$scenarios/impact_slab.toml" \
  --out "$work/impact_two" $impact --threads 1 -q >"$work/impact_two.log" 2>&1 ||
  { cat "$work/impact_two.log"; fail "impact on two ranks"; }
grep -q '"penetration_depth_m"' "$work/impact_one/summary.json" || fail "no impact summary"
for f in history.csv projectile.csv summary.json; do
  cmp "$work/impact_one/$f" "$work/impact_two/$f" || fail "impact: $f on 2 ranks differs"
done
python3 "$here/vtk_pieces_check.py" "$work/impact_one" "$work/impact_two" 2 ||
  fail "impact: VTK pieces on 2 ranks"
echo "ok: the impact test on 2 ranks gives the one-rank files"
# the packing by cells (sample.generator = "cells"): every rank makes its cells' spheres, none
# holds the whole sample; the run on 2 ranks x 2 threads and on 4 ranks gives the one-rank files,
# sample.satdem (written by slices through rank 0) included; a sample-only run writes VTK pieces
cells=(--set 'sample.generator="cells"' --set time.max_steps=600 --set output.vtk_every=300 -q)
"$satdem" run "$scenarios/triaxial.toml" --out "$work/cells_one" "${cells[@]}" --threads 2 \
  >"$work/cells_one.log" 2>&1
[ -s "$work/cells_one/summary.json" ] || { cat "$work/cells_one.log"; fail "cells on one rank"; }
for case in "2 2" "4 1"; do
  set -- $case
  "$mpiexec" -np "$1" --oversubscribe --bind-to none "$satdem" run "$scenarios/triaxial.toml" \
    --out "$work/cells_$1" "${cells[@]}" --threads "$2" >"$work/cells_$1.log" 2>&1
  for f in history.csv summary.json sample.satdem; do
    cmp "$work/cells_one/$f" "$work/cells_$1/$f" || fail "the packing by cells: $f on $1 ranks differs"
  done
  python3 "$here/vtk_pieces_check.py" "$work/cells_one" "$work/cells_$1" "$1" ||
    fail "the packing by cells: VTK pieces on $1 ranks"
done
"$satdem" run "$scenarios/sample.toml" --out "$work/cells_sample_one" \
  --set 'sample.generator="cells"' -q >"$work/cells_sample_one.log" 2>&1 ||
  { cat "$work/cells_sample_one.log"; fail "a sample-only packing by cells on one rank"; }
"$mpiexec" -np 2 --oversubscribe --bind-to none "$satdem" run "$scenarios/sample.toml" \
  --out "$work/cells_sample_two" --set 'sample.generator="cells"' -q \
  >"$work/cells_sample_two.log" 2>&1 ||
  { cat "$work/cells_sample_two.log"; fail "a sample-only packing by cells on two ranks"; }
for f in summary.json sample.satdem; do
  cmp "$work/cells_sample_one/$f" "$work/cells_sample_two/$f" ||
    fail "a sample-only packing by cells: $f on 2 ranks differs"
done
python3 "$here/vtk_pieces_check.py" "$work/cells_sample_one" "$work/cells_sample_two" 2 1 ||
  fail "a sample-only packing by cells: VTK pieces on 2 ranks"
# a packing that jams (a box 3.75 diameters thin) stops every rank with the message, status 2
timeout 120 "$mpiexec" -np 2 --oversubscribe --bind-to none "$satdem" run "$scenarios/sample.toml" \
  --out "$work/cells_jam" --set 'sample.generator="cells"' --set "sample.size_m=[0.05,0.05,0.03]" \
  --set sample.seed=7 -q >"$work/cells_jam.log" 2>&1
status=$?
[ "$status" = 2 ] || { cat "$work/cells_jam.log"; fail "a jammed packing by cells: status $status"; }
grep -q "cannot be reached in this box" "$work/cells_jam.log" ||
  { cat "$work/cells_jam.log"; fail "no message for a jammed packing by cells"; }
echo "ok: the packing by cells on 2 and 4 ranks gives the one-rank files; a jam stops every rank"
# a sample file (sample.file, the whole generator's sample of the first run above): every rank
# reads the lines in its share of the file's bytes, and the spheres are measured over the ranks
# (I_r found again for sample.links_per_sphere, the statistics): on 2 ranks x 2 threads and on 4
# the one-rank files, sample.satdem included, which is the file read (the same spheres and I_r);
# the impact test's cylinder cut from a file (its spheres numbered again) on 2 ranks as on one
from_file=(--set "sample.file=\"$work/one/sample.satdem\"" --set time.max_steps=600 -q)
# (stopped by time.max_steps: exit status 4, the files written)
"$satdem" run "$scenarios/triaxial.toml" --out "$work/file_one" "${from_file[@]}" --threads 2 \
  >"$work/file_one.log" 2>&1
[ -s "$work/file_one/summary.json" ] || { cat "$work/file_one.log"; fail "a sample file on one rank"; }
cmp "$work/one/sample.satdem" "$work/file_one/sample.satdem" ||
  fail "a sample file: the run's sample.satdem is not the file it read"
for case in "2 2" "4 1"; do
  set -- $case
  "$mpiexec" -np "$1" --oversubscribe --bind-to none "$satdem" run "$scenarios/triaxial.toml" \
    --out "$work/file_$1" "${from_file[@]}" --threads "$2" >"$work/file_$1.log" 2>&1
  [ -s "$work/file_$1/summary.json" ] || { cat "$work/file_$1.log"; fail "a sample file on $1 ranks"; }
  for f in history.csv summary.json sample.satdem; do
    cmp "$work/file_one/$f" "$work/file_$1/$f" || fail "a sample file: $f on $1 ranks differs"
  done
done
cut=(--set "sample.file=\"$work/impact_one/sample.satdem\"" --set 'test.target="cylinder"'
  --set test.duration_s=0.00004 --set output.vtk_every=0 -q)
"$satdem" run "$scenarios/impact_slab.toml" --out "$work/cut_one" "${cut[@]}" --threads 2 \
  >"$work/cut_one.log" 2>&1 || { cat "$work/cut_one.log"; fail "a cylinder from a file on one rank"; }
"$mpiexec" -np 2 --oversubscribe --bind-to none "$satdem" run "$scenarios/impact_slab.toml" \
  --out "$work/cut_two" "${cut[@]}" --threads 1 >"$work/cut_two.log" 2>&1 ||
  { cat "$work/cut_two.log"; fail "a cylinder from a file on two ranks"; }
for f in history.csv projectile.csv summary.json sample.satdem; do
  cmp "$work/cut_one/$f" "$work/cut_two/$f" || fail "a cylinder from a file: $f on 2 ranks differs"
done
whole=$(grep -m1 '"spheres"' "$work/impact_one/summary.json" | tr -dc 0-9)
kept=$(grep -m1 '"spheres"' "$work/cut_one/summary.json" | tr -dc 0-9)
[ -n "$kept" ] && [ "$kept" -lt "$whole" ] && [ $((kept * 10)) -gt $((whole * 7)) ] ||
  fail "the cylinder cut from a file kept $kept of $whole spheres (pi / 4 of them expected)"
echo "ok: a sample file on 2 and 4 ranks, and a cylinder cut from one on 2, give the one-rank files"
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
# on several ranks a checkpoint is a manifest and one slice per rank in one folder beside it (the
# older folder removed); a checkpoint of one rank is one file, the slices of a manifest it
# replaced removed
slices=$(ls "$work/ck_two_four/checkpoint.satdem-ckpt".slices-*/ | grep -c 'satdem-slice$')
[ "$slices" = 4 ] || fail "the checkpoint of 4 ranks has $slices slices"
[ "$(ls -d "$work/ck_two_four/checkpoint.satdem-ckpt".slices-* | wc -l)" = 1 ] ||
  fail "the checkpoint of 4 ranks left two folders of slices"
ls -d "$work/ck_two_one/checkpoint.satdem-ckpt".slices-* >/dev/null 2>&1 &&
  fail "a checkpoint of one rank left the slices of the manifest it replaced"
"$satdem" resume "$work/ck_two_four" --check >"$work/ck_check.log" 2>&1 ||
  { cat "$work/ck_check.log"; fail "resume --check of a checkpoint by slices"; }
echo "ok: a checkpoint of 4 ranks is a manifest and 4 slices; --check reads them all"
# a damaged, a missing or a foreign slice stops every rank with a message naming it, status 2
resume_refused() {  # resume_refused NAME PATTERN: resume $work/NAME on 2 ranks, refused with PATTERN
  timeout 120 "$mpiexec" -np 2 --oversubscribe --bind-to none "$satdem" resume "$work/$1" \
    -q >"$work/$1.log" 2>&1
  local status=$?
  [ "$status" = 2 ] || { cat "$work/$1.log"; fail "$1: status $status"; }
  grep -q -- "$2" "$work/$1.log" || { cat "$work/$1.log"; fail "$1: no message '$2'"; }
}
for damage in truncated missing foreign; do
  cp -r "$work/ck_two_four" "$work/ck_slice_$damage"
  slice=$(ls "$work/ck_slice_$damage/checkpoint.satdem-ckpt".slices-*/slice-00003.satdem-slice)
  case $damage in
    truncated) truncate -s 5000 "$slice"; pattern="slice-00003.satdem-slice" ;;
    missing) rm "$slice"; pattern="slice-00003.satdem-slice: missing" ;;
    foreign) cp "$(ls "$work/ck_slice_$damage/checkpoint.satdem-ckpt".slices-*/slice-00002.satdem-slice)" "$slice"
             pattern="not the slice the checkpoint" ;;
  esac
  resume_refused "ck_slice_$damage" "$pattern"
done
echo "ok: a truncated, missing or foreign slice stops every rank with its message"
# a damaged checkpoint (rank 0 alone reads it) stops every rank with its message, status 2
cp -r "$work/ck_two_four" "$work/ck_damaged"
truncate -s 5000 "$work/ck_damaged/checkpoint.satdem-ckpt"
timeout 120 "$mpiexec" -np 2 --oversubscribe --bind-to none "$satdem" resume "$work/ck_damaged" \
  -q >"$work/ck_damaged.log" 2>&1
status=$?
[ "$status" != 0 ] && [ "$status" != 124 ] || fail "a damaged checkpoint on two ranks: status $status"
grep -q "truncated" "$work/ck_damaged.log" ||
  { cat "$work/ck_damaged.log"; fail "no message for a damaged checkpoint on two ranks"; }
echo "ok: a damaged checkpoint stops every rank with its message"
# a damaged sample file (read by slices) stops every rank with its message, status 2
head -c 3000 "$work/ck_damaged/sample.satdem" >"$work/damaged.satdem"
timeout 120 "$mpiexec" -np 2 --oversubscribe --bind-to none "$satdem" run \
  "$scenarios/triaxial.toml" --out "$work/damaged_sample" -q \
  --set "sample.file=\"$work/damaged.satdem\"" >"$work/damaged_sample.log" 2>&1
status=$?
[ "$status" = 2 ] || { cat "$work/damaged_sample.log"; fail "a damaged sample on two ranks: status $status"; }
grep -q "truncated" "$work/damaged_sample.log" ||
  { cat "$work/damaged_sample.log"; fail "no message for a damaged sample on two ranks"; }
echo "ok: a damaged sample file stops every rank with its message"
# refused with a message, exit status 2, on every rank (no rank left waiting for the others)
timeout 300 "$mpiexec" -np 2 --oversubscribe --bind-to none "$satdem" run \
  "$scenarios/triaxial.toml" --out "$work/two" -q >"$work/again.log" 2>&1
status=$?
[ "$status" != 0 ] && [ "$status" != 124 ] || fail "a second run into $work/two: status $status"
grep -q "already holds a run" "$work/again.log" ||
  { cat "$work/again.log"; fail "no message for an --out that holds a run"; }
# 2.3e7 spheres: past the 2e7 one process accepts, refused on one rank by the scenario check and
# on two (2e7 per rank) by the memory check, before the sample is generated (a 24 GB machine
# holds far less than the two parts, about 55 GB each) and on every rank
big=(--set "sample.size_m=[2.0,2.0,1.2]" -q)
timeout 300 "$satdem" run "$scenarios/triaxial.toml" --out "$work/big_one" "${big[@]}" \
  >"$work/big_one.log" 2>&1
status=$?
[ "$status" = 2 ] || { cat "$work/big_one.log"; fail "2.3e7 spheres on one rank: status $status"; }
grep -q "run it on several MPI ranks" "$work/big_one.log" ||
  { cat "$work/big_one.log"; fail "no message for 2.3e7 spheres on one rank"; }
timeout 300 "$mpiexec" -np 2 --oversubscribe --bind-to none "$satdem" run \
  "$scenarios/triaxial.toml" --out "$work/big_two" "${big[@]}" >"$work/big_two.log" 2>&1
status=$?
[ "$status" != 0 ] && [ "$status" != 124 ] || fail "2.3e7 spheres on two ranks: status $status"
grep -q "on each of the 2 ranks on this machine" "$work/big_two.log" ||
  { cat "$work/big_two.log"; fail "no memory message for 2.3e7 spheres on two ranks"; }
echo "ok: 2.3e7 spheres: refused on one rank by the limit, on two by the memory check"
# the undrained (sample) water: one pressure from the walls' volume, every sphere's copy of it,
# saturated at 600 MPa so that it carries pressure (about 430 MPa by then) into the deviatoric phase
undrained=(--set material.water_model=undrained --set material.saturation=1
  --set test.max_axial_strain=0.002 --set output.vtk_every=0 -q)
"$satdem" run "$scenarios/triaxial.toml" --out "$work/undrained_one" --threads 2 "${undrained[@]}" \
  >"$work/undrained_one.log" 2>&1 || { cat "$work/undrained_one.log"; fail "undrained on one rank"; }
"$mpiexec" -np 2 --oversubscribe --bind-to none "$satdem" run "$scenarios/triaxial.toml" \
  --out "$work/undrained_two" --threads 1 "${undrained[@]}" >"$work/undrained_two.log" 2>&1 ||
  { cat "$work/undrained_two.log"; fail "undrained on two ranks"; }
for f in history.csv summary.json pore_pressure.csv; do
  cmp "$work/undrained_one/$f" "$work/undrained_two/$f" ||
    fail "undrained water: $f on 2 ranks differs from one rank"
done
echo "ok: the undrained water on 2 ranks: history.csv, summary.json, pore_pressure.csv the one-rank run's"
"$mpiexec" -np 2 --oversubscribe --bind-to none "$satdem" check "$scenarios/triaxial.toml" \
  >"$work/check.log" 2>&1
[ $? != 0 ] || fail "satdem check on 2 ranks should be refused"
grep -q "and 'satdem impact-study' run on several ranks" \
  "$work/check.log" || { cat "$work/check.log"; fail "no message for the refused command"; }
echo "ok: refusals"
# ranks x threads past the cores with OpenMP's default wait (the tests run with
# OMP_WAIT_POLICY=passive): rank 0 warns once, with the remedy; the bad key then stops the run
# before anything is computed
cores=$(env -u OMP_NUM_THREADS -u OMP_THREAD_LIMIT nproc)  # nproc counts OMP_NUM_THREADS
env -u OMP_WAIT_POLICY -u GOMP_SPINCOUNT "$mpiexec" -np 2 --oversubscribe --bind-to none \
  "$satdem" run "$scenarios/triaxial.toml" --out "$work/spin" --threads "$cores" \
  --set time.max_steps=-1 -q >"$work/spin.log" 2>&1
[ "$(grep -c "2 ranks x $cores threads on this machine's $cores cores" "$work/spin.log")" = 1 ] ||
  { cat "$work/spin.log"; fail "no single warning for 2 ranks x $cores threads on $cores cores"; }
grep -q "time.max_steps" "$work/spin.log" || { cat "$work/spin.log"; fail "no message for the bad key"; }
OMP_WAIT_POLICY=passive "$mpiexec" -np 2 --oversubscribe --bind-to none "$satdem" run \
  "$scenarios/triaxial.toml" --out "$work/spin" --threads "$cores" --set time.max_steps=-1 -q \
  >"$work/passive.log" 2>&1
grep -q "threads on this machine" "$work/passive.log" &&
  { cat "$work/passive.log"; fail "a warning with OMP_WAIT_POLICY=passive"; }
echo "ok: 2 ranks x $cores threads on $cores cores are warned of OpenMP's spinning, and not when passive"
# satdem reproduce on 2 ranks shares its runs out (a quick campaign cut short, as the test
# LabTests.ReproduceSetReachesEveryRun does): every run's summary.json and every target's value
# are the one-rank campaign's
sets="--set sample.links_per_sphere=10 --set test.strain_rate_per_s=20 --set time.damping=0.3
      --set test.max_axial_strain=0.001 --set test.max_mean_stress_MPa=50"
# shellcheck disable=SC2086
"$satdem" reproduce --quick -j2 --law recommended --out "$work/camp_one" $sets >"$work/camp_one.log" 2>&1 ||
  { cat "$work/camp_one.log"; fail "reproduce on one rank"; }
# shellcheck disable=SC2086
"$mpiexec" -np 2 --oversubscribe --bind-to none "$satdem" reproduce --quick -j1 --law recommended \
  --out "$work/camp_two" $sets >"$work/camp_two.log" 2>&1 ||
  { cat "$work/camp_two.log"; fail "reproduce on two ranks"; }
runs=$(same_runs "$work/camp_one" "$work/camp_two" reproduce) || exit 1
[ "$runs" -ge 5 ] || fail "the quick campaign should have run at least 5 runs, not $runs"
python3 - "$work/camp_one/summary.json" "$work/camp_two/summary.json" <<'PY' || fail "targets differ"
import json, sys
one, two = (json.load(open(f)) for f in sys.argv[1:3])
values = lambda s: {t["name"]: t["value"] for t in s["targets"]}
assert values(one) == values(two), "the targets' values differ"
assert two["ranks"] == 2, two["ranks"]
PY
echo "ok: satdem reproduce on 2 ranks: $runs runs and every target as on one rank"
# satdem impact-study on 2 ranks shares its runs out too (a tiny target, two speeds, no thick
# target, as tests/scenario/test_impact_study.cpp): every run's summary.json as on one rank
tiny="--velocities 300,600 --cases sr0 --no-thick --set sample.size_m=[0.06,0.06,0.03]
      --set sample.compacity=0.5 --set sample.seed=3 --set projectile.diameter_m=0.0127
      --set projectile.length_m=0.05 --set projectile.mass_kg=0.02 --set test.clamped_rim_m=0"
# shellcheck disable=SC2086
"$satdem" impact-study --quick -j2 --out "$work/study_one" $tiny >"$work/study_one.log" 2>&1 ||
  { cat "$work/study_one.log"; fail "impact-study on one rank"; }
# shellcheck disable=SC2086
"$mpiexec" -np 2 --oversubscribe --bind-to none "$satdem" impact-study --quick -j1 \
  --out "$work/study_two" $tiny >"$work/study_two.log" 2>&1 ||
  { cat "$work/study_two.log"; fail "impact-study on two ranks"; }
runs=$(same_runs "$work/study_one" "$work/study_two" impact-study) || exit 1
[ "$runs" -ge 2 ] || fail "the tiny study should have run 2 runs, not $runs"
[ -s "$work/study_two/report.md" ] || fail "impact-study on 2 ranks wrote no report.md"
echo "ok: satdem impact-study on 2 ranks: $runs runs as on one rank"

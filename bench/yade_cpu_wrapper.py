# Runs the YADE anchor (yade_cpm_bench.py in the working directory, or $YADE_ANCHOR) unchanged, and
# also reports the CPU time of its timed loop, for a loaded, shared machine where the wall time
# of a one-thread run includes the time spent waiting for a core.
#   yade -n -x -jTHREADS yade_cpu_wrapper.py [steps] [scale]
# time.time() is replaced by a clock whose readings are floats (the wall time, so the anchor's
# own line is unchanged) that also carry the process CPU time; the last difference the anchor
# takes is its timed O.run(steps), whose CPU seconds are printed on a second line.
import os, sys, time
_wall, _cpu = time.time, time.process_time
_last = {}

class _Reading(float):
    def __new__(cls):
        r = float.__new__(cls, _wall())
        r.cpu = _cpu()
        return r
    def __sub__(self, other):
        if isinstance(other, _Reading):
            _last['cpu'] = self.cpu - other.cpu
        return float(self) - float(other)

time.time = _Reading
# (yade runs this file with __file__ set to the yade launcher, so look in the working directory)
anchor = os.environ.get('YADE_ANCHOR') or os.path.join(os.getcwd(), 'yade_cpm_bench.py')
exec(compile(open(anchor).read(), anchor, 'exec'))
time.time = _wall
steps = int(sys.argv[1]) if len(sys.argv) > 1 else 2000
ni = O.interactions.countReal()
print("YADE_CPU cpu_s=%.3f cpu_us_per_step=%.1f Minteraction_steps_per_cpu_s=%.3f"
      % (_last['cpu'], 1e6 * _last['cpu'] / steps, ni * steps / _last['cpu'] / 1e6))

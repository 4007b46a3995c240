"""Ruckig's time-optimal durations for the cases on stdin, one per line.

Each input line: p0 v0 a0 pf vf af vmax amax jmax (one degree of freedom).
Each output line: the duration Ruckig finds (a trajectory it calculates offline), or "error".
Used by tests/tests/ruckig.rs as the independent reference for paw's S-curves.
"""
import sys

from ruckig import InputParameter, Result, Ruckig, Trajectory


def main():
    otg = Ruckig(1)
    traj = Trajectory(1)
    for line in sys.stdin:
        x = [float(v) for v in line.split()]
        if len(x) != 9:
            continue
        inp = InputParameter(1)
        inp.current_position = [x[0]]
        inp.current_velocity = [x[1]]
        inp.current_acceleration = [x[2]]
        inp.target_position = [x[3]]
        inp.target_velocity = [x[4]]
        inp.target_acceleration = [x[5]]
        inp.max_velocity = [x[6]]
        inp.max_acceleration = [x[7]]
        inp.max_jerk = [x[8]]
        try:
            res = otg.calculate(inp, traj)
        except RuntimeError:
            res = None
        if res in (Result.Working, Result.Finished):
            print(repr(traj.duration))
        else:
            print("error")
        sys.stdout.flush()


if __name__ == "__main__":
    main()

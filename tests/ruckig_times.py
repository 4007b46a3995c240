"""Ruckig's own per-solve time (OutputParameter.calculation_duration, µs) on the cases on stdin.

Argument: the degrees of freedom. Each input line: p0… v0… a0… pf… vf… af… vmax… amax… jmax…
(one value per degree of freedom each), as `solve_times cases` prints them. Prints the median
over the cases of each case's fastest of five calculations, in ns, the cases Ruckig solved and
the cases given. Used by `cargo xtask ruckig-times`, beside paw's times of the same cases.
"""
import sys

from ruckig import InputParameter, OutputParameter, Result, Ruckig


def main():
    n = int(sys.argv[1])
    rows = [[float(v) for v in line.split()] for line in sys.stdin if line.strip()]
    otg = Ruckig(n, 0.001)
    best = [None] * len(rows)
    for _ in range(5):
        for i, x in enumerate(rows):
            col = lambda k: x[k * n:(k + 1) * n]
            inp = InputParameter(n)
            inp.current_position = col(0)
            inp.current_velocity = col(1)
            inp.current_acceleration = col(2)
            inp.target_position = col(3)
            inp.target_velocity = col(4)
            inp.target_acceleration = col(5)
            inp.max_velocity = col(6)
            inp.max_acceleration = col(7)
            inp.max_jerk = col(8)
            out = OutputParameter(n)
            otg.reset()
            res = otg.update(inp, out)
            if res not in (Result.Working, Result.Finished):
                continue
            ns = out.calculation_duration * 1000.0
            best[i] = ns if best[i] is None else min(best[i], ns)
    ok = sorted(b for b in best if b is not None)
    median = ok[len(ok) // 2] if ok else 0
    print(f"{median:.0f} {len(ok)} {len(rows)}")


if __name__ == "__main__":
    main()

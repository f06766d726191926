"""``rrp3-model-report``: the model's numbers beside the report's (ROBOT_CARD.md).

Evaluates the packaged model at the report's reference state
q = (pi/2, -0.2, pi/3), qd = (5, 2, 8), qdd = (4, 1, 2) and prints K, U and
tau from the three inverse-dynamics methods next to the printed values.
Exit status 1 if any differs from the report by more than its last digit.
"""
from __future__ import annotations

import math
import sys

import numpy as np

from .robot import load_robot

__all__ = ["REPORT", "REFERENCE_STATE", "comparison", "main"]

#: The report's printed results (eqs. 21, 22, 27, 31, 32), 4 decimals.
REPORT = {"K [J]": (8.8520,), "U [J]": (10.8680,), "tau [N m, N, N m]": (4.6117, -15.9957, 3.2947)}
_TOL = 5e-5
#: The report's reference state (q, qd, qdd).
REFERENCE_STATE = (np.array([math.pi / 2, -0.2, math.pi / 3]), np.array([5.0, 2.0, 8.0]),
                   np.array([4.0, 1.0, 2.0]))


def comparison(robot) -> list[tuple[str, str, tuple, tuple, bool]]:
    """(quantity, method, model values, report values, match) at the reference state."""
    q, qd, qdd = REFERENCE_STATE
    rows = [("K [J]", "B(q)", (robot.kinetic_energy(q, qd),)), ("U [J]", "links", (robot.potential_energy(q),))]
    for method in ("lagrange_derivatives", "lagrange", "newton_euler"):
        rows.append(("tau [N m, N, N m]", method, tuple(robot.inverse_dynamics(q, qd, qdd, method=method))))
    out = []
    for name, how, values in rows:
        ref = REPORT[name]
        out.append((name, how, tuple(float(v) for v in values), ref,
                    all(abs(v - r) <= _TOL for v, r in zip(values, ref))))
    return out


def main(argv: list[str] | None = None) -> int:
    """Print the comparison table; return 0 when every number matches the report."""
    args = sys.argv[1:] if argv is None else argv
    robot = load_robot(args[0] if args else None)
    q, qd, qdd = REFERENCE_STATE
    print(f"RRP3 model ({robot.params.source}) at q = (pi/2, -0.2, pi/3), qd = (5, 2, 8), qdd = (4, 1, 2)")
    ok = True
    for name, how, values, ref, good in comparison(robot):
        ok &= good
        fmt = lambda xs: ", ".join(f"{x:.4f}" for x in xs)
        print(f"  {name:18s} {how:21s} model ({fmt(values)})  report ({fmt(ref)})  {'ok' if good else 'DIFFERS'}")
    np.set_printoptions(precision=6, suppress=True)
    print("  B(q) =\n" + str(robot.mass_matrix(q)))
    print(f"  C(q, qd) qd = {robot.coriolis_matrix(q, qd) @ qd}")
    print(f"  g(q) = {robot.gravity(q)}")
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())

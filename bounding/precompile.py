"""`make compile`: build the compiled shooting libraries (bounding.compiled) that the paper's gaits use,
by solving them once: the hop and both bounding cases at k_t = 250 N m/rad, E0 = 300 J, flexible and
rigid. Later processes load them from the cache without calling the compiler."""
from __future__ import annotations

import time

from bounding import compiled as CC
from bounding.gait import solve_gait

CASES = ((0.0, 0.0), (0.5, -0.2), (1.0, -0.4))


def main():
    t0 = time.perf_counter()
    if not CC.active():
        print("bounding: compilation is off or impossible; nothing to build")
        return
    for model in ("flexible", "rigid"):
        for xdot, thetadot in CASES:
            gait = solve_gait(250.0, 300.0, xdot, thetadot, model=model, raise_on_failure=False)
            print(f"{model:8s} ({xdot:g}, {thetadot:g}): {gait.status.label}")
    libs = sorted(CC.cache_dir().glob("*.so"))
    print(f"{len(libs)} compiled libraries in {CC.cache_dir()} ({time.perf_counter() - t0:.1f} s)")


if __name__ == "__main__":
    main()

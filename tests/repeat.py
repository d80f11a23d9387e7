"""`make test-repeat N`: the whole suite N times in a row (default 20), each run's output kept in
build/test-repeat/run-K.log; prints one line a run and, at the end, every failed test with the runs it failed
in. Exit 1 if any run failed. Run it with the second core busy too (e.g. beside `make paper`) to find a test
that fails only under load."""
import collections
import pathlib
import re
import subprocess
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parent.parent


def main(argv) -> int:
    n = int(argv[0]) if argv else 20
    if n < 1:
        print(f"test-repeat: N must be an integer >= 1, got {argv[0]!r}", file=sys.stderr)
        return 2
    logs = ROOT / "build" / "test-repeat"
    logs.mkdir(parents=True, exist_ok=True)
    failed = collections.defaultdict(list)
    for k in range(1, n + 1):
        t0 = time.monotonic()
        run = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider"], cwd=ROOT,
                             capture_output=True, text=True)
        log = logs / f"run-{k}.log"
        log.write_text(run.stdout + run.stderr)
        names = re.findall(r"^(?:FAILED|ERROR) (\S+)", run.stdout, re.M)
        for name in names:
            failed[name].append(k)
        summary = (run.stdout.strip().splitlines() or ["no output"])[-1]
        print(f"run {k}/{n}: exit {run.returncode} in {time.monotonic() - t0:.0f} s: {summary.strip('= ')}"
              + (f" (see {log.relative_to(ROOT)})" if run.returncode else ""), flush=True)
        if run.returncode and not names:
            failed[f"(run {k}: exit {run.returncode}, no test named)"].append(k)
    for name, runs in sorted(failed.items()):
        print(f"FAILED in {len(runs)} of {n} runs (runs {', '.join(map(str, runs))}): {name}")
    print(f"{n - len({r for runs in failed.values() for r in runs})} of {n} runs passed")
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))

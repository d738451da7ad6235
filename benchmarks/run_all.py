#!/usr/bin/env python3
"""Run every benchmarks/bench_*.py in turn (`make bench`); each prints its figures and writes benchmarks/results/."""
import pathlib
import subprocess
import sys


def main():
    here = pathlib.Path(__file__).resolve().parent
    failed = []
    for bench in sorted(here.glob('bench_*.py')):
        print(f'==== {bench.name}', flush=True)
        if subprocess.call([sys.executable, str(bench)] + sys.argv[1:]) != 0:
            failed.append(bench.name)
    if failed:
        print('failed: ' + ', '.join(failed))
    return 1 if failed else 0


if __name__ == '__main__':
    sys.exit(main())

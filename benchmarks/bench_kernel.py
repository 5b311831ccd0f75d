"""Steps and decisions per second of the compiled trial loop, against plain Python.

Usage: python benchmarks/bench_kernel.py [bodyexp bench options]
(the same as ``bodyexp bench --json``; prints one JSON object).
"""

import sys

from bodyexp.interfaces.cli import main

if __name__ == "__main__":
    sys.exit(main(["bench", "--json", *sys.argv[1:]]))

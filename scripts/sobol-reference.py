#!/usr/bin/env python3
"""Writes tests/data/sobol-reference.txt: the first 1,024 unscrambled Sobol' points of scipy.

scipy.stats.qmc.Sobol(d, scramble=False) uses Joe & Kuo's new-joe-kuo-6.21201 direction
numbers in Gray-code order, as src/uq/sobol.rs does. The file keeps, for d = 1000, dimensions
0-19 and a few high ones (0-based), each coordinate as the integer x * 2^32 (exact: scipy's
points are multiples of 2^-30). tests/val_sobol.rs compares them bit for bit.

Usage: python3 -m venv /tmp/sp && /tmp/sp/bin/pip install scipy
       /tmp/sp/bin/python scripts/sobol-reference.py > tests/data/sobol-reference.txt
"""

import scipy
from scipy.stats import qmc

POINTS = 1024
DIMENSIONS = 1000
KEPT = list(range(20)) + [99, 255, 499, 998, 999]


def main():
    x = qmc.Sobol(DIMENSIONS, scramble=False).random(POINTS)
    print(f"# scipy {scipy.__version__} qmc.Sobol({DIMENSIONS}, scramble=False), first {POINTS} points")
    print("# columns: the 0-based dimensions below; values x * 2^32")
    print("dimensions " + " ".join(str(d) for d in KEPT))
    for row in x:
        values = []
        for d in KEPT:
            bits = row[d] * 2**32
            assert bits == int(bits), (d, row[d])
            values.append(str(int(bits)))
        print(" ".join(values))


if __name__ == "__main__":
    main()

"""Floating-point operations a program executed, from a callgrind profile with instruction detail.

callgrind counts every executed instruction by address; this script disassembles the profiled
binary (``objdump``) and sums the double-precision arithmetic (add, sub, mul, div, sqrt, min,
max, and fused multiply-adds as two) by width: one lane for scalar ``…sd`` instructions, two,
four or eight for ``…pd`` on xmm, ymm or zmm registers. Only the binary's own code counts
(libm and libc do not: the batch loop calls neither).

Profile with addresses, then count; the difference between two runs that differ only in their
passes over the data (``REPS``) removes the set-up::

    valgrind --tool=callgrind --dump-instr=yes --dump-line=no --compress-pos=no \\
        --compress-strings=no --callgrind-out-file=run.out target/release/examples/profile
    python scripts/flops.py target/release/examples/profile run.out [--base base.out] [--per N]
"""

from __future__ import annotations

import argparse
import collections
import re
import subprocess
from pathlib import Path

ARITHMETIC = re.compile(r"^v?(add|sub|mul|div|sqrt|min|max|f[n]?m(?:add|sub)(?:\d{3})?)(s|p)d$")


def disassemble(binary: Path) -> dict[int, tuple[str, str]]:
    """Address → (mnemonic, operands) of every instruction of ``binary``."""
    text = subprocess.run(
        ["objdump", "-d", "--no-show-raw-insn", "-M", "intel", str(binary)],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    table = {}
    for line in text.splitlines():
        match = re.match(r"\s*([0-9a-f]+):\s+(\S+)\s*(.*)", line)
        if match:
            table[int(match.group(1), 16)] = (match.group(2), match.group(3))
    return table


def executed(profile: Path, binary: Path) -> collections.Counter[int]:
    """Executed count per instruction address of ``binary``'s own code."""
    counts: collections.Counter[int] = collections.Counter()
    own = False
    after_call = False
    for line in profile.read_text().splitlines():
        if line.startswith("ob="):
            own = Path(line[3:].strip()).name == binary.name
        elif line.startswith("calls="):
            # The next cost line is the call's inclusive cost, not an instruction's own.
            after_call = True
        elif line.startswith("0x"):
            if not after_call and own:
                address, count = line.split()[:2]
                counts[int(address, 16)] += int(count)
            after_call = False
    return counts


def flops(profile: Path, binary: Path, table: dict[int, tuple[str, str]]) -> dict[str, int]:
    """Instructions and floating-point operations (by lanes) that ``profile`` executed."""
    result: collections.Counter[str] = collections.Counter()
    for address, count in executed(profile, binary).items():
        result["instructions"] += count
        mnemonic, operands = table.get(address, ("?", ""))
        match = ARITHMETIC.match(mnemonic)
        if not match:
            continue
        if match.group(2) == "s":
            lanes = 1
        else:
            lanes = 8 if "zmm" in operands else 4 if "ymm" in operands else 2
        per_lane = 2 if match.group(1).startswith(("fm", "fnm")) else 1
        result["flops"] += count * lanes * per_lane
        result[f"flops in {lanes}-lane instructions"] += count * lanes * per_lane
    return dict(result)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("binary", type=Path)
    parser.add_argument("profile", type=Path)
    parser.add_argument("--base", type=Path, help="a profile to subtract (the set-up only)")
    parser.add_argument("--per", type=int, default=1, help="divide by this (configurations)")
    args = parser.parse_args()
    table = disassemble(args.binary)
    counts = flops(args.profile, args.binary, table)
    if args.base:
        for key, value in flops(args.base, args.binary, table).items():
            counts[key] = counts.get(key, 0) - value
    for key in sorted(counts):
        print(f"{key}: {counts[key] / args.per:.1f}")


if __name__ == "__main__":
    main()

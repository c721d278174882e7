#!/usr/bin/env python3
"""Global loads per loop iteration of the neighbour passes, from the compiled sm_90 code.

Reads a `cuobjdump -sass` listing of src/solver/cuda/engine.cu's object and prints, for every
loop (a backward branch) of the kernels whose demangled name contains --kernel, its static size,
its global loads (LDG, and of them the 16-byte LDG.E.128) and the loads whose address registers
the loop never writes: loop-invariant loads, issued again on every iteration although their value
cannot change, and its IEEE-rounded float divisions (each has one
`FCHK`, the check that sends a quotient to the slow path). Static counts, not a profile: a loop body holds every
branch of the pair term (fluid and wall neighbours, packed and unpacked records), of which one
pair runs a part.

No card is needed. cuobjdump is not in the CUDA toolkit installed here; NVIDIA's wheel has it:
  pip download --no-deps nvidia-cuda-cuobjdump -d /tmp/cuobjdump
  unzip -o /tmp/cuobjdump/*.whl -d /tmp/cuobjdump/x
  /tmp/cuobjdump/x/nvidia/cu13/bin/cuobjdump -sass \\
      build-gpu/src/solver/CMakeFiles/concal_solver_cuda.dir/cuda/engine.cu.o > engine.sass
  python3 bench/sass_loop_loads.py engine.sass --kernel ContinuityMomentumPass
"""
import argparse
import re
import subprocess

INSTRUCTION = re.compile(r"\s*/\*([0-9a-f]{4,})\*/\s+(.*?)\s*;")
BRANCH = re.compile(r"\bBRA\s+(?:[!P0-9T]+,\s*)?0x([0-9a-f]+)")
ADDRESS = re.compile(r"\[R(\d+)\.64")


def demangle(name):
    try:
        return subprocess.run(["c++filt", name], capture_output=True, text=True).stdout.strip()
    except OSError:
        return name


def destination_registers(text):
    """Registers an instruction writes (its first operand), or none for stores and branches."""
    tokens = text.replace(",", " ").split()
    if tokens and tokens[0].startswith("@"):
        tokens = tokens[1:]
    if len(tokens) < 2 or tokens[0].startswith(("ST", "BRA", "RED", "ATOM", "CALL")):
        return []
    match = re.fullmatch(r"R(\d+)", tokens[1])
    if not match:
        return []
    first = int(match.group(1))
    op = tokens[0]
    width = 4 if ".128" in op else 2 if (".64" in op or "WIDE" in op) else 1
    return [first + k for k in range(width)]


def loops_of(instructions):
    for address, text in instructions:
        match = BRANCH.search(text)
        if match and int(match.group(1), 16) <= address:
            yield int(match.group(1), 16), address


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("listing", help="output of cuobjdump -sass")
    parser.add_argument("--kernel", default="", help="part of the demangled kernel name")
    parser.add_argument("--min-loads", type=int, default=1, help="loops with fewer loads are left out")
    args = parser.parse_args()

    functions = re.split(r"\n\s*Function : ", open(args.listing).read())[1:]
    print("kernel | loop | instructions | LDG | LDG.E.128 | loop-invariant LDG | FCHK")
    for function in functions:
        name = demangle(function.split("\n", 1)[0].strip())
        if args.kernel not in name:
            continue
        short = re.search(r"pass_over_current_neighbours<concal::solver::(\w+)>", name)
        label = short.group(1) if short else name[:60]
        instructions = [(int(m.group(1), 16), m.group(2))
                        for m in map(INSTRUCTION.match, function.split("\n")) if m]
        for first, last in loops_of(instructions):
            body = [(a, t) for a, t in instructions if first <= a <= last]
            written = {r for _, t in body for r in destination_registers(t)}
            loads = [t for _, t in body if "LDG" in t]
            if len(loads) < args.min_loads:
                continue
            invariant = 0
            for t in loads:
                m = ADDRESS.search(t)
                if m and not {int(m.group(1)), int(m.group(1)) + 1} & written:
                    invariant += 1
            wide = sum(1 for t in loads if "LDG.E.128" in t)
            divisions = sum(1 for _, t in body if "FCHK" in t)
            print(f"{label} | 0x{first:x}-0x{last:x} | {len(body)} | {len(loads)} | {wide} | "
                  f"{invariant} | {divisions}")


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Checks that the AVX2 kernel's wide-register code stays in functions of internal linkage.

Usage: check_avx2_symbols.py OBJDUMP NM SUFFIX OBJECT...

Of the OBJECTs, the one whose path ends in SUFFIX (e.g. normal_equations_avx2.cpp.o) is
disassembled; every function that uses a ymm or zmm register must be a local symbol (nm type
't'), so that the linker can never substitute it for a same-named function of another object
(the one-definition-rule trap of compiling shared inline code with different -m flags). Fails
also when no function uses ymm registers (the kernel would not be AVX2 code at all).
"""
import re
import subprocess
import sys


def run(*cmd):
    return subprocess.run(cmd, capture_output=True, text=True, check=True).stdout


def main():
    objdump, nm, suffix, *objects = sys.argv[1:]
    matches = [o for o in objects if o.endswith(suffix)]
    if len(matches) != 1:
        sys.exit(f"expected one object ending in {suffix}, got {matches}")
    obj = matches[0]
    wide, fn = set(), None
    for line in run(objdump, "-d", "--no-show-raw-insn", obj).splitlines():
        m = re.match(r"^[0-9a-f]+ <(.+)>:$", line)
        if m:
            fn = m.group(1)
        elif fn is not None and re.search(r"%[yz]mm[0-9]", line):
            wide.add(fn)
    binding = {}
    for line in run(nm, obj).splitlines():
        parts = line.split()
        if len(parts) == 3:
            binding[parts[2]] = parts[1]
    if not wide:
        sys.exit(f"{obj}: no function uses ymm/zmm registers: the kernel is not AVX2 code")
    bad = [f for f in sorted(wide) if binding.get(f) != "t"]
    for f in bad:
        print(f"{obj}: {f} uses ymm/zmm registers but has symbol type "
              f"'{binding.get(f, '?')}', not local 't'")
    if bad:
        sys.exit(1)
    print(f"{obj}: {len(wide)} function(s) with ymm/zmm code, all local: " + ", ".join(sorted(wide)))


if __name__ == "__main__":
    main()

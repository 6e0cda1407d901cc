#!/usr/bin/env python3
"""Lists the functions defined at namespace scope in C++ sources that are longer than a limit
(default 100 lines), longest first: `tools/function_lengths.py [LIMIT] [DIRS...]` (default src
apps). A heuristic (braces counted outside strings and comments), for finding the long ones."""
import re, sys, pathlib
limit = int(sys.argv[1]) if len(sys.argv) > 1 else 100
roots = sys.argv[2:] or ['src', 'apps']
rows = []
for root in roots:
    for p in pathlib.Path(root).rglob('*'):
        if p.suffix not in ('.cpp', '.h', '.cc'): continue
        lines = p.read_text(errors='replace').split('\n')
        i = 0
        while i < len(lines):
            l = lines[i]
            if l and not l[0].isspace() and not l.startswith(('}', '#', '//', 'namespace', 'using', 'enum', 'struct', 'class', 'template', 'extern', 'static_assert')) and '(' in l:
                # gather signature until '{' or ';'
                j = i; sig = ''
                while j < len(lines) and j < i + 12:
                    sig += lines[j]
                    if lines[j].rstrip().endswith(('{', ';', '}')): break
                    j += 1
                if sig.rstrip().endswith('{') and '=' not in sig.split('(')[0]:
                    depth = 0; k = j
                    for k in range(j, len(lines)):
                        s = re.sub(r'"(\\.|[^"\\])*"', '""', lines[k]); s = re.sub(r"'(\\.|[^'\\])'", "''", s); s = s.split('//')[0]
                        depth += s.count('{') - s.count('}')
                        if depth == 0: break
                    n = k - i + 1
                    name = re.search(r'([\w:~]+(?:operator\S+)?)\s*\(', sig)
                    if n > limit: rows.append((n, f'{p}:{i+1}', name.group(1) if name else '?'))
                    i = k
            i += 1
for n, loc, name in sorted(rows, reverse=True): print(f'{n:5d}  {loc}  {name}')

"""Module-level dependency cycles inside each crate of the workspace (docs/architecture.md).

    python3 tools/module_cycles.py crates            # one line per crate: its cycles, or "none"
    python3 tools/module_cycles.py crates iris       # and the module graph of the crates named

A module depends on another when it names it through `crate::…`, `super::…` or `child::…` paths (brace groups
expanded), or uses an item it re-exports from a child; names re-exported by lib.rs resolve to their module, and
capitalised items defined in lib.rs count as the root module. Test modules and comments are left out. Exits 1 when
a crate has a cycle."""
import os, re, sys, itertools
found = False
root = sys.argv[1]
for crate in sorted(os.listdir(root)):
    src = os.path.join(root, crate, 'src')
    if not os.path.isdir(src): continue
    files = {}
    for d, _, fs in os.walk(src):
        for f in fs:
            if f.endswith('.rs'):
                p = os.path.join(d, f); rel = os.path.relpath(p, src)[:-3].split(os.sep)
                if rel[-1] in ('mod', 'lib', 'main'): rel = rel[:-1]
                files['::'.join(rel)] = open(p).read()
    mods = set(files)
    # items re-exported at the root: name -> module
    reexp = {}
    lib = files.get('', '')
    for m in re.finditer(r'pub use ([a-z_]+)::\{?([^;]*?)\}?;', lib):
        for name in re.split(r'[,\s]+', m.group(2)):
            if name: reexp[name.strip()] = m.group(1)
    edges = {m: set() for m in mods}
    for m, text in files.items():
        text = re.sub(r'#\[cfg\(test\)\]\s*mod tests \{.*', '', text, flags=re.S)
        text = re.sub(r'//.*', '', text)
        # expand one level of `use crate::{a, b::c}` / `use super::{a, b}` groups
        def expand(mt):
            head, items = mt.group(1), mt.group(2)
            return ' '.join(f'{head}::{i.strip()}' for i in items.split(',') if i.strip())
        text = re.sub(r'(crate|super)::\{([^{}]*)\}', expand, text)
        for path in re.findall(r'crate::([A-Za-z_][\w:]*)', text):
            parts = path.split('::')
            target = None
            for k in range(len(parts), 0, -1):
                cand = '::'.join(parts[:k])
                if cand in mods: target = cand; break
            if target is None and parts[0] in reexp: target = reexp[parts[0]]
            if target is None and parts[0][:1].isupper(): target = ''  # an item defined in lib.rs
            if target is not None and target != m and not (target and m.startswith(target + "::")): edges[m].add(target)
        base = m.split('::')
        for path in re.findall(r'super::([A-Za-z_][\w:]*)', text):
            parent = base[:-1]
            parts = path.split('::')
            target = None
            for k in range(len(parts), 0, -1):
                cand = '::'.join(parent + parts[:k])
                if cand in mods: target = cand; break
            if target is None: target = '::'.join(parent)
            if target != m: edges[m].add(target)
        # a module naming its child module (child::f(), but not `pub use child::X` re-exports or `mod child`)
        body = re.sub(r'pub use [^;]*;', '', text)
        body = re.sub(r'(pub )?mod \w+;', '', body)
        for child in mods:
            parent = '::'.join(child.split('::')[:-1])
            if parent == m and child:
                name = child.split('::')[-1]
                if re.search(r'\b' + name + r'::', body): edges[m].add(child)
        # names this module re-exports from a child and then uses itself
        for mm in re.finditer(r'pub use (\w+)::\{?([^;]*?)\}?;', text):
            child = (m + '::' if m else '') + mm.group(1)
            if child not in mods: continue
            for name in re.split(r'[,\s]+', mm.group(2)):
                name = name.strip()
                if name and re.search(r'\b' + re.escape(name) + r'\b', body): edges[m].add(child)
    # cycles among modules (excluding the root lib, which re-exports everything)
    def reach(a):
        seen, stack = set(), [a]
        while stack:
            x = stack.pop()
            for y in edges.get(x, ()):
                if y not in seen: seen.add(y); stack.append(y)
        return seen
    cyc = [(a, b) for a, b in itertools.combinations(sorted(mods), 2) if b in reach(a) and a in reach(b)]
    found = found or bool(cyc)
    print(crate, "cycles:", cyc if cyc else "none")
    if crate in sys.argv[2:]: print({k: sorted(v) for k, v in edges.items()})
sys.exit(1 if found else 0)

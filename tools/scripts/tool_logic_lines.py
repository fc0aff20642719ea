#!/usr/bin/env python3
# Usage: tools/scripts/tool_logic_lines.py REPO_ROOT TOOL... (e.g. . mvnav-odom mvnav-cliff)
"""Per tool: wc -l; code lines (no blank/comment); of them includes, flag declarations (add_option/add_flag
chains, CLI::App, add_*_flags functions and calls, the structs the flags bind to), printing (fmt::print and
os << statements); the rest is the tool's own logic (wiring, mapping flags to library params, checks)."""
import re, sys
FLAG_START = re.compile(r'^\s*(app\.(add_option|add_flag|set_version_flag)|auto\*\s+\w+\s*=|mvnav::tools::add_\w+_flags\(app|add_\w+_flags\(app|mvnav::tools::add_config_flag\(app|CLI::App app\{|const (char\*|std::string) \w+ = "[A-Z][a-z ]+";)')
PRINT_START = re.compile(r'^\s*(fmt::print\(|os << )')
STRUCT = re.compile(r'^struct (Options|PictureFlags\b.*) \{|^struct \w*Flags\b.*\{')
def count(paths):
    tot=code=inc=flags=prints=0
    for p in paths:
        lines=open(p).read().split('\n')
        if lines and lines[-1]=='': lines=lines[:-1]
        block=None; depth_b=0; mode=None; depth=0
        for ln in lines:
            tot+=1
            s=ln.strip()
            if not s or s.startswith('//'): continue
            code+=1
            if s.startswith('#include') or s.startswith('#pragma'): inc+=1; continue
            if block:
                flags+=1; depth_b+=ln.count('{')-ln.count('}')
                if depth_b<=0: block=None
                continue
            if re.match(r'^void add_\w+_flags\(', s) or STRUCT.match(s):
                block=True; depth_b=ln.count('{')-ln.count('}'); flags+=1; continue
            if mode is None:
                if FLAG_START.match(ln): mode='f'
                elif PRINT_START.match(ln): mode='p'
                depth=0
            if mode:
                if mode=='f': flags+=1
                else: prints+=1
                depth+=ln.count('(')+ln.count('{')-ln.count(')')-ln.count('}')
                if s.endswith(';') and depth<=0: mode=None
    return tot,code,inc,flags,prints
for tool in sys.argv[2:]:
    import glob
    files=sorted(glob.glob(f"{sys.argv[1]}/tools/{tool}/*.[ch]pp"))
    t,c,i,f,p=count(files)
    print(f"{tool:16s} wc -l {t:4d}  code {c:4d}  includes {i:3d}  flags {f:4d}  printing {p:3d}  own logic {c-i-f-p:4d}")

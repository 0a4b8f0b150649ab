#!/usr/bin/env python3
"""The include rules of the source tree's rooms (docs/architecture.md, "Rooms and what each may include").

    common/<area>/   the libraries: may include common/ headers only (any area), never services/ or tools/
    services/<name>/ one service each: common/ and its own folder, never another service's files nor tools/
    tools/<name>/    the command-line tools: common/ and tools/ (a tool may use another tool's library), never
                     services/

A quoted include is resolved as the compiler would: beside the including file first, then on the include roots
(common/, every tools/<name>/ that exports its folder, every services/<name>/). Includes that resolve to none of
them (third-party, generated IDL headers) are not the rooms' business. Exit status 1 with one line per offence.

    python3 tests/layout/check_includes.py SOURCE_DIR
    python3 tests/layout/check_includes.py --self-test
"""
import os
import re
import sys
import tempfile

INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"', re.M)
SOURCES = ('.hpp', '.h', '.cpp', '.cc', '.c', '.in')


def room_of(root, path):
    """('common', area) / ('services', name) / ('tools', name) / None for a path under root."""
    rel = os.path.relpath(path, root).split(os.sep)
    if len(rel) >= 2 and rel[0] in ('common', 'services', 'tools'):
        return rel[0], rel[1]
    return None


def roots(root):
    out = [os.path.join(root, 'common')]
    for top in ('tools', 'services'):
        base = os.path.join(root, top)
        if os.path.isdir(base):
            out += [os.path.join(base, d) for d in sorted(os.listdir(base)) if os.path.isdir(os.path.join(base, d))]
    out.append(root)  # "services/x/y.hpp" spelled from the top
    return out


def resolve(root, including, name, include_roots):
    here = os.path.join(os.path.dirname(including), name)
    if os.path.isfile(here):
        return os.path.realpath(here)
    for r in include_roots:
        p = os.path.join(r, name)
        if os.path.isfile(p):
            return os.path.realpath(p)
    return None


def allowed(src, dst):
    """May a file of room src include a file of room dst?"""
    if dst is None or src is None:
        return True
    if dst[0] == 'common':
        return True
    if src[0] == 'common':
        return False  # common/ includes nothing from services/ or tools/
    if src[0] == 'services':
        return dst == src  # its own folder only
    if src[0] == 'tools':
        return dst[0] == 'tools'
    return True


def check(root):
    root = os.path.realpath(root)
    include_roots = roots(root)
    offences = []
    for top in ('common', 'services', 'tools'):
        for dirpath, dirnames, filenames in os.walk(os.path.join(root, top)):
            dirnames[:] = [d for d in dirnames if d not in ('node_modules', '__pycache__')]
            for f in sorted(filenames):
                if not f.endswith(SOURCES):
                    continue
                path = os.path.join(dirpath, f)
                src = room_of(root, os.path.realpath(path))
                with open(path, encoding='utf-8', errors='replace') as fh:
                    text = fh.read()
                for m in INCLUDE.finditer(text):
                    target = resolve(root, path, m.group(1), include_roots)
                    if target is None:
                        continue
                    dst = room_of(root, target)
                    if not allowed(src, dst):
                        line = text.count('\n', 0, m.start()) + 1
                        offences.append('%s:%d: includes "%s" (%s/%s) from %s/%s' % (
                            os.path.relpath(path, root), line, m.group(1), dst[0], dst[1], src[0], src[1]))
    return offences


def self_test():
    """The rules catch what they must and let the rest be."""
    files = {
        'common/a/x.hpp': '#pragma once\n',
        'common/b/y.cpp': '#include "a/x.hpp"\n#include "third_party.h"\n',
        'common/b/bad.cpp': '#include "main.hpp"\n',                 # a service's file (on its include root)
        'common/b/bad2.cpp': '#include "tools/t/lib.hpp"\n',         # a tool's, spelled from the top
        'services/s/main.hpp': '#pragma once\n',
        'services/s/main.cpp': '#include "main.hpp"\n#include "a/x.hpp"\n',
        'services/u/main.cpp': '#include "../s/main.hpp"\n',         # another service's file
        'services/u/tool.cpp': '#include "lib.hpp"\n',               # a tool's library
        'tools/t/lib.hpp': '#pragma once\n',
        'tools/v/main.cpp': '#include "lib.hpp"\n#include "a/x.hpp"\n',
        'tools/v/bad.cpp': '#include "services/s/main.hpp"\n',
    }
    with tempfile.TemporaryDirectory() as d:
        for rel, text in files.items():
            os.makedirs(os.path.dirname(os.path.join(d, rel)), exist_ok=True)
            with open(os.path.join(d, rel), 'w') as fh:
                fh.write(text)
        got = sorted(o.split(':')[0] for o in check(d))
    want = sorted(['common/b/bad.cpp', 'common/b/bad2.cpp', 'services/u/main.cpp', 'services/u/tool.cpp',
                   'tools/v/bad.cpp'])
    if got != want:
        print('self-test: offences %s, expected %s' % (got, want))
        return 1
    print('self-test: the rules catch %d offences and pass the rest' % len(want))
    return 0


def main(argv):
    if len(argv) == 2 and argv[1] == '--self-test':
        return self_test()
    if len(argv) != 2:
        print(__doc__)
        return 2
    offences = check(argv[1])
    for o in offences:
        print(o)
    if offences:
        print('%d include(s) across the rooms\' rules (docs/architecture.md)' % len(offences))
        return 1
    print('include rules hold')
    return 0


if __name__ == '__main__':
    sys.exit(main(sys.argv))

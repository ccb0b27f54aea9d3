#!/usr/bin/env python3
"""golden_numbers_compare: two recordings of tests/golden/answers.json differ
only in how numbers are spelled.

Every entry's status and content type must be equal, and its body must parse
to the same JSON document up to number spelling: the same structure, the
same strings (the "version" member may differ), and every number read as a
double bit-identical to the other's (struct.pack('<d') compared, so -0.0 and
0.0 differ).  Non-JSON bodies must be byte-identical.

usage: golden_numbers_compare.py OLD_ANSWERS.json NEW_ANSWERS.json
Prints one line per entry and a tally; exits 1 on any difference."""
import json
import struct
import sys


def bits(x):
    return struct.pack('<d', float(x))


def compare(a, b, path, out):
    """Appends to out a description of each difference; counts numbers."""
    if isinstance(a, bool) or isinstance(b, bool) or a is None or b is None:
        if a is not b and a != b:
            out['diffs'].append('%s: %r vs %r' % (path, a, b))
        return
    if isinstance(a, (int, float)) and isinstance(b, (int, float)):
        out['numbers'] += 1
        if bits(a) != bits(b):
            out['diffs'].append('%s: %r vs %r' % (path, a, b))
        elif type(a) is not type(b):
            out['diffs'].append('%s: %r (%s) vs %r (%s)' % (path, a, type(a).__name__, b,
                                                               type(b).__name__))
        return
    if type(a) is not type(b):
        out['diffs'].append('%s: %s vs %s' % (path, type(a).__name__, type(b).__name__))
        return
    if isinstance(a, dict):
        if list(a) != list(b):
            out['diffs'].append('%s: members %s vs %s' % (path, list(a), list(b)))
            return
        for k in a:
            if k == 'version' and path == '':
                continue
            compare(a[k], b[k], path + '/' + k, out)
    elif isinstance(a, list):
        if len(a) != len(b):
            out['diffs'].append('%s: length %d vs %d' % (path, len(a), len(b)))
            return
        for i, (x, y) in enumerate(zip(a, b)):
            compare(x, y, '%s/%d' % (path, i), out)
    elif a != b:
        out['diffs'].append('%s: %r vs %r' % (path, a, b))


def main():
    old = json.load(open(sys.argv[1]))
    new = json.load(open(sys.argv[2]))
    bad = 0
    total_numbers = 0
    respelled = 0
    if list(old) != list(new):
        print('entries differ: %s vs %s' % (sorted(old), sorted(new)))
        return 1
    for name in old:
        o, n = old[name], new[name]
        out = {'diffs': [], 'numbers': 0}
        for k in ('status', 'content_type'):
            if o.get(k) != n.get(k):
                out['diffs'].append('%s: %r vs %r' % (k, o.get(k), n.get(k)))
        ob, nb = o.get('body', ''), n.get('body', '')
        try:
            # floats kept as Python floats (doubles), ints as ints
            oj, nj = json.loads(ob), json.loads(nb)
        except ValueError:
            if ob != nb:
                out['diffs'].append('non-JSON body differs')
        else:
            compare(oj, nj, '', out)
        total_numbers += out['numbers']
        changed = ob != nb
        respelled += changed
        if out['diffs']:
            bad += 1
            print('DIFF %s: %s' % (name, '; '.join(out['diffs'][:5])))
        else:
            print('ok   %s: %d numbers bit-identical, body %s (%d -> %d bytes)' % (
                name, out['numbers'], 'respelled' if changed else 'unchanged', len(ob), len(nb)))
    print('%d entries, %d numbers compared, %d bodies respelled, %d with differences' % (
        len(old), total_numbers, respelled, bad))
    return 1 if bad else 0


if __name__ == '__main__':
    sys.exit(main())

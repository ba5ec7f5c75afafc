#!/usr/bin/python3
"""List C functions longer than a limit and files longer than a limit (issue 13).

Usage: tools/lengths.py [--func N] [--file N] [--allow FILE] PATH...
  PATH is a .c/.h file or a folder (its *.c and *.h, not recursive).
  Prints one line per finding:
    FILE:LINE: function NAME is N lines (over 150)
    FILE: file is N lines (over 1200)
  With --allow, findings whose key is on the allow-list are printed with "allowed: " in
  front and do not count; the exit status is 1 if any other finding remains, else 0.
  An allow-list line is "KEY  issue N why", KEY being FILE:FUNCTION or FILE; '#' starts a
  comment. A line without "issue N" is an error (exit 2), so every entry says what will
  shrink it. Entries that match nothing are listed as "stale: " (not a failure).

A function's length counts its lines from the first line of its declaration (return type
or attribute) to the line holding its closing brace, both included. The scanner blanks comments, string and character
literals and preprocessor lines first (keeping the line breaks), so braces inside them do
not count; it takes a top-level '{' as a function body when the text before it ends in ')'
(ANSI) or when a declarator's ')' is followed only by parameter declarations (K&R),
and as data (an initializer, a struct/union/enum) otherwise.
"""
import os
import re
import sys

KEYWORDS = {"if", "while", "for", "switch", "return", "sizeof", "__attribute__",
            "_Alignas", "_Static_assert", "__declspec", "alignas", "defined"}


def blank(text):
    """Comments, literals and preprocessor lines replaced by spaces; newlines kept."""
    out = []
    i, n = 0, len(text)
    line_start = True   # only whitespace so far on this line
    while i < n:
        c = text[i]
        if c == "\n":
            out.append(c)
            line_start = True
            i += 1
            continue
        if line_start and c == "#":
            # a preprocessor line, with its backslash continuations
            while i < n and text[i] != "\n":
                if text[i] == "\\" and i + 1 < n and text[i + 1] == "\n":
                    out.append(" \n")
                    i += 2
                    continue
                if text.startswith("/*", i):   # a comment may run on past the line
                    j = text.find("*/", i + 2)
                    j = n if j < 0 else j + 2
                    out.append(re.sub(r"[^\n]", " ", text[i:j]))
                    i = j
                    continue
                out.append(" ")
                i += 1
            continue
        if not c.isspace():
            line_start = False
        if text.startswith("/*", i):
            j = text.find("*/", i + 2)
            j = n if j < 0 else j + 2
            out.append(re.sub(r"[^\n]", " ", text[i:j]))
            i = j
            continue
        if text.startswith("//", i):
            while i < n and text[i] != "\n":
                if text[i] == "\\" and i + 1 < n and text[i + 1] == "\n":
                    out.append(" \n")
                    i += 2
                    continue
                out.append(" ")
                i += 1
            continue
        if c in "\"'":
            out.append(c)
            i += 1
            while i < n and text[i] != c and text[i] != "\n":
                if text[i] == "\\" and i + 1 < n:
                    out.append(" \n" if text[i + 1] == "\n" else "  ")
                    i += 2
                    continue
                out.append(" ")
                i += 1
            if i < n and text[i] == c:
                out.append(c)
                i += 1
            continue
        out.append(c)
        i += 1
    return "".join(out)


def drop_attributes(header):
    """The header with each __attribute__((...)) blanked, its parentheses balanced."""
    out = header
    for m in re.finditer(r"\b__attribute__\s*\(", header):
        depth, i = 0, header.index("(", m.start())
        j = i
        while j < len(header):
            depth += {"(": 1, ")": -1}.get(header[j], 0)
            if depth == 0:
                break
            j += 1
        out = out[:m.start()] + " " * (j + 1 - m.start()) + out[j + 1:]
    return out


def function_name(header):
    """The identifier before the first '(' that is not a keyword or attribute."""
    for m in re.finditer(r"([A-Za-z_]\w*)\s*\(", drop_attributes(header)):
        if m.group(1) not in KEYWORDS:
            return m.group(1)
    return None


def functions(text):
    """(name, first line, last line) of every function definition in C source text."""
    src = blank(text)
    found = []
    depth = 0
    segs = []         # (start offset, text) of ';'-ended segments since the last block
    seg_start = 0     # where the segment now being read begins
    body = None       # (name, start offset) of the function whose body is open
    for i, c in enumerate(src):
        if depth == 0 and c == ";":
            segs.append((seg_start, src[seg_start:i]))
            seg_start = i + 1
        elif c == "{":
            if depth == 0:
                body = None
                cur = src[seg_start:i]
                if re.search(r"\)\s*$", cur) and "=" not in cur:
                    body = (function_name(cur), seg_start)
                elif not cur.strip() and segs:
                    # K&R: 'int f(a, b) int a; char *b; {' -- the declarator and the first
                    # parameter declaration make one ';'-ended segment, any further
                    # declarations (no parentheses, no initializers) one each
                    k = len(segs) - 1
                    while k >= 0 and segs[k][1].strip() and not re.search(r"[(=]", segs[k][1]):
                        k -= 1
                    if (k >= 0 and "=" not in segs[k][1] and
                            re.search(r"\)\s*[A-Za-z_][^()=]*$", segs[k][1])):
                        body = (function_name(segs[k][1]), segs[k][0])
                if body and body[0] is None:
                    body = None
            depth += 1
        elif c == "}":
            depth -= 1
            if depth < 0:
                depth = 0
            if depth == 0:
                if body:
                    name, off = body
                    # its first line: the declaration's first word (type, attribute)
                    head = off + len(src[off:i]) - len(src[off:i].lstrip())
                    first = src.count("\n", 0, head) + 1
                    last = src.count("\n", 0, i) + 1
                    found.append((name, first, last))
                body = None
                segs = []
                seg_start = i + 1
    return found


def sources(paths):
    for p in paths:
        if os.path.isdir(p):
            for f in sorted(os.listdir(p)):
                if f.endswith((".c", ".h")):
                    yield os.path.join(p, f)
        else:
            yield p


def read_allow(path):
    allow = {}
    with open(path, encoding="utf-8") as fh:
        for no, line in enumerate(fh, 1):
            line = line.split("#", 1)[0].strip()
            if not line:
                continue
            key = line.split()[0]
            if not re.search(r"\bissue\s+\d+", line):
                sys.stderr.write("%s:%d: entry '%s' names no issue (write 'issue N why')\n"
                                 % (path, no, key))
                sys.exit(2)
            allow[key] = no
    return allow


def main(argv):
    func_max, file_max, allow_path, paths = 150, 1200, None, []
    i = 1
    while i < len(argv):
        a = argv[i]
        if a in ("--func", "--file", "--allow") and i + 1 < len(argv):
            v = argv[i + 1]
            if a == "--allow":
                allow_path = v
            elif not v.isdigit():
                sys.stderr.write("lengths: %s wants a number, not '%s'\n" % (a, v))
                return 2
            elif a == "--func":
                func_max = int(v)
            else:
                file_max = int(v)
            i += 2
            continue
        if a.startswith("-"):
            sys.stderr.write(__doc__.split("\n\n")[1] + "\n")
            return 2
        paths.append(a)
        i += 1
    if not paths:
        sys.stderr.write(__doc__.split("\n\n")[1] + "\n")
        return 2
    allow = read_allow(allow_path) if allow_path else {}
    used = set()
    over = 0
    for f in sources(paths):
        try:
            with open(f, encoding="utf-8", errors="replace") as fh:
                text = fh.read()
        except OSError as e:
            sys.stderr.write("lengths: %s: %s\n" % (f, e.strerror))
            return 2
        findings = []
        nlines = text.count("\n") + (0 if text.endswith("\n") or not text else 1)
        if nlines > file_max:
            findings.append((f, "%s: file is %d lines (over %d)" % (f, nlines, file_max)))
        for name, first, last in functions(text):
            n = last - first + 1
            if n > func_max:
                findings.append(("%s:%s" % (f, name), "%s:%d: function %s is %d lines (over %d)"
                                 % (f, first, name, n, func_max)))
        for key, msg in findings:
            if key in allow:
                used.add(key)
                print("allowed: " + msg)
            else:
                print(msg)
                over += 1
    for key in sorted(set(allow) - used):
        print("stale: %s (allow-list line %d) is no longer over the limit" % (key, allow[key]))
    return 1 if over and allow_path is not None else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))

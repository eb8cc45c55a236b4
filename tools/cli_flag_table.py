#!/usr/bin/python3
"""Prints the Markdown flag table of `dimkit CMD --help` in docs/cli.md's form
(| flag | default | meaning |), from the binary itself: paste it into the command's section when
a flag is added or changed. tests/apps/cli_docs_test.cc checks that every flag the help lists is
in that section with the help's default.

Usage: tools/cli_flag_table.py CMD [SUBCMD] [--dimkit build/apps/dimkit]
"""
import os
import subprocess
import sys

args = sys.argv[1:]
dimkit = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "build", "apps", "dimkit")
if "--dimkit" in args:
    i = args.index("--dimkit")
    dimkit = args[i + 1]
    del args[i:i + 2]
if not args:
    sys.exit(__doc__)
help_text = subprocess.run([dimkit] + args + ["--help"], check=True, capture_output=True, text=True).stdout
COLUMN = 30  # CLI11 pads the option text to this column, or wraps the description below it
rows = []
for text in help_text.splitlines():
    if not text.startswith("  -"):
        if rows and text.startswith(" " * COLUMN) and text.strip():
            rows[-1]["meaning"] += (" " if rows[-1]["meaning"] else "") + text.strip()
        continue
    padded = len(text) > COLUMN and text[COLUMN - 1] == " "
    option = (text[:COLUMN] if padded else text).strip()
    meaning = text[COLUMN:].strip() if padded else ""
    names, _, rest = option.partition(" ")
    long_names = [n for n in names.split(",") if n.startswith("--")]
    if not long_names or long_names[0] in ("--help", "--quiet", "--threads"):
        continue
    typ, _, default = rest.partition("=")
    if default.endswith(" ..."):
        default, typ = default[:-4], typ + " ..."
    rows.append({"name": long_names[0], "type": typ.strip(), "default": default, "meaning": meaning})
print("| flag | default | meaning |")
print("|---|---|---|")
for r in rows:
    meaning = r["meaning"].replace("|", "\\|")
    typ = r["type"].replace(" REQUIRED", "")
    notes = []
    if "REQUIRED" in r["type"]:
        notes.append("required")
    if typ.endswith(" ..."):
        notes.append("repeatable" if "," not in r["default"] else "comma separated")
        typ = typ[:-4]
    if typ and typ not in ("TEXT", "INT", "UINT", "FLOAT", "BOOLEAN"):
        notes.append(typ)
    lead = f"({', '.join(notes)}) " if notes else ""
    print(f"| `{r['name']}` | {r['default'] or '-'} | {lead}{meaning} |")

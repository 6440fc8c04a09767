"""Write table1.md and table1.csv: our Table 1 cells beside the paper's (and PFM, IAC beyond the paper).

    python scripts/table1.py --sweep sr2l=outputs/table1/sr2l pfm=outputs/table1/pfm [iac=outputs/table1/iac] \
        --out outputs/table1_report
"""

from __future__ import annotations

import argparse
import json

from cep.analysis.report import collect_cells, table1_rows, write_table1


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--sweep", nargs="+", required=True, metavar="AGENT=DIR",
                        help="an agent name and its Table 1 sweep folder")
    parser.add_argument("--out", default="outputs/table1_report")
    args = parser.parse_args(argv)
    results = {}
    for item in args.sweep:
        agent, sep, folder = item.partition("=")
        if not sep:
            parser.error(f"--sweep expects AGENT=DIR, got {item!r}")
        results[agent] = collect_cells(folder)
        if not results[agent]:
            parser.error(f"no evaluation.json under {folder}")
    rows = table1_rows(results)
    csv_path, md_path = write_table1(rows, args.out)
    print(json.dumps({"csv": str(csv_path), "md": str(md_path),
                      "cells": {a: len(c) for a, c in results.items()}}))


if __name__ == "__main__":
    main()

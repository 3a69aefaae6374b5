"""python -m pmm.verify [--quick] [--out DIR] [--docs FILE] [--from JSON]: the verification
suite.

Writes DIR/verify.json, DIR/verify.md and the plots DIR/*.png; with --docs also the Markdown
page FILE with its plots beside it (how docs/accuracy.md is made). --from JSON writes them from
the verify.json of an earlier run instead of running the suite (the page of a run made without
--docs). Exit status 0 when the suite ran (failing cases are reported, not raised), 2 on a wrong
command line.
"""

from __future__ import annotations

import argparse
import shutil
import sys
from pathlib import Path


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m pmm.verify", allow_abbrev=False,
                                     description="Error against run time, and stability cases.")
    parser.add_argument("--quick", action="store_true",
                        help="coarser resolutions (a few minutes on 2 cores)")
    parser.add_argument("--out", default="out/verify", metavar="DIR",
                        help="output directory (default out/verify)")
    parser.add_argument("--docs", metavar="FILE",
                        help="also write the Markdown page FILE, plots beside it")
    parser.add_argument("--from", dest="source", metavar="JSON",
                        help="write the outputs from an earlier run's verify.json, run nothing")
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    out = Path(args.out)
    report = None
    if args.source is not None:
        import json

        try:
            report = json.loads(Path(args.source).read_text())
        except (OSError, ValueError) as err:
            print(f"pmm.verify: error: --from {args.source}: {err}", file=sys.stderr)
            return 2
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        print(f"pmm.verify: error: --out {out}: {err.strerror}", file=sys.stderr)
        return 2

    from .report import markdown, plots, run_suite, write_json

    if report is None:
        report = run_suite(args.quick, log=lambda s: print(s, flush=True))
    write_json(report, out)
    images = plots(report, out)
    (out / "verify.md").write_text(markdown(report, images))
    if args.docs:
        page = Path(args.docs)
        prefix = page.stem + "_"
        for img in images:
            shutil.copyfile(out / img, page.parent / (prefix + img))
        page.write_text(markdown(report, [prefix + img for img in images]))
    print(f"wrote {out / 'verify.json'}, {out / 'verify.md'}"
          + (f", {', '.join(images)}" if images else " (no plots: matplotlib is not installed)"))
    return 0


if __name__ == "__main__":
    sys.exit(main())

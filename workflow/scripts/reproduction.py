"""Every number, table and verdict of REPRODUCTION.md, from the committed cubes (nothing is trained
or evaluated here).

    python workflow/scripts/reproduction.py --write          # rewrite REPRODUCTION.md's generated blocks
    python workflow/scripts/reproduction.py --check          # exit 1 where the document and the cubes disagree
    python workflow/scripts/reproduction.py --scale quick    # one scale's blocks on stdout

The generated blocks are cogapp blocks (`cog -r` rewrites them in place, `cog --check` fails when a
rerun would change one): each is a line of Python between the markers that calls a function of this
module (hypember.claims.render's, re-exported here), and what it returns lies between that line
and the end marker. `--write` and `--check` run
cog with this folder on its path; `cog -r -I workflow/scripts REPRODUCTION.md` is the same.

A scale's column comes from the committed evidence, reference/<scale>/cubes, and says which run
they hold (seeds, episodes, from the cube's own config attribute). The claims, their verdict rule
and the page's blocks live in the package, hypember.claims (paper.yaml: the paper's numbers and
claims; verdict, run, claims, render): this script is their command line.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

# the blocks the page's cog lines call (`import reproduction as r; r.<name>()`), and what the tests read
from hypember.claims.claims import CLAIMS  # noqa: F401
from hypember.claims.render import (  # noqa: F401
    ROOT,
    SCALES,
    WIDE_AGENTS,
    WIDE_NOISE,
    cases,
    claim_sections,
    claim_words,
    claims_in_full,
    compare,
    competence,
    curves,
    degradation,
    findings,
    headline,
    interval,
    label,
    lambdas,
    lr,
    method,
    num,
    pct,
    q_values,
    reading,
    results,
    robustness,
    run,
    runs,
    scales,
    seed_means,
    signed,
    squash,
    table,
    training,
    verdicts,
    width_answer,
    width_rule,
    width_sentence,
    width_step,
)
from hypember.claims.run import Run  # noqa: F401
from hypember.claims.verdict import WORD, Comparison, Result, judge, per_env, summary  # noqa: F401

DOCUMENT = ROOT / "REPRODUCTION.md"
OTHERS = ROOT / "README.md", ROOT / "docs" / "studies.md"  # their generated blocks: the headline, the width step


# ----------------------------------------------------------------------------- command line
def cog(*args: str) -> int:
    from cogapp import Cog

    sys.modules.setdefault("reproduction", sys.modules[__name__])
    return Cog().main(["cog", "-I", str(Path(__file__).parent), *args])


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    what = parser.add_mutually_exclusive_group()
    what.add_argument("--write", action="store_true", help="rewrite the document's generated blocks")
    what.add_argument("--check", action="store_true", help="exit 1 where the document and the cubes disagree")
    what.add_argument("--scale", help="print one scale's blocks")
    what.add_argument("--compare", type=Path, metavar="RUN",
                      help="your run (e.g. results/quick) beside the committed run of its scale")
    parser.add_argument("--against", metavar="SCALE", help="with --compare: the committed run to compare with")
    parser.add_argument("--doc", default=str(DOCUMENT), help="the document (default: REPRODUCTION.md)")
    args = parser.parse_args()
    docs = [args.doc, *map(str, OTHERS)]
    if args.write:
        return cog("-r", *docs)
    if args.check:
        status = cog("--check", "--diff", "--check-fail-msg=rerun: python workflow/scripts/reproduction.py --write",
                     *docs)
        return 1 if status else 0
    if args.compare:
        print(compare(args.compare, args.against))
        return 0
    scale = args.scale or "quick"
    for block in (runs(), competence(scale), curves(scale), robustness(scale), lambdas(scale), claims_in_full()):
        print(block)
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Measurement: the lines of ggfit/ and studies/ (wc -l), and whose they are, by git blame.

Every line of HEAD's `.py` files under ggfit/ and studies/ is attributed by `git blame -M -C` (moves and copies
between files followed) to the commit that wrote it, and that commit to one of:
- "before BASE": a commit at or before BASE (default 033c2f5, where the layered redesign began);
- a capability added after BASE, by the commits listed in CAPABILITIES (each with its first line of log);
- "the house": every other commit after BASE up to FIXED (the redesign, its tidying, merges, fixes);
- "after FIXED": the commits after FIXED (default eab2a45, the end of the tidy), which fix the defects that user tests
  of every door found in all of the above.
"before BASE" plus "the house" is the code BASE had, as the redesign left it; the capabilities are on top. A commit
not listed counts as the house. Beside it, each class's own net: lines added minus removed by its non-merge commits
(git log --numstat), which needs no blame. Needs a git checkout with its history.

    python benchmarks/line_count.py [--base 033c2f5] [--fixed eab2a45] [--rev HEAD]
"""

import argparse
import collections
import subprocess
import sys

CAPABILITIES = {
    "reliability (nothing an input names overwritten, signals, one set of checks)":
        "4faeb18 9676739 df70fe3 c5f76ad f972904 da90e14 0bb6c79 ae33700 467522d 21ea43f 375462d 5075871 e35a597",
    "a real record end to end (own satellite, residuals, AEM, IGRF at the epoch, file versions)":
        "9dfb215 6a820be 90da46c 1c2ecab 531753f 4195028 2dce8d3 b7df7d3 3a02260 0037a4b d604ac1 20ede78 bcdf3f9 "
        "d062d49 ba4e5bf b7e0d6d adead8c 26d2297 045bf41 3d7c7df d4618d7 ce2bf68 c7243ea 1a60d43 d845a3c 475d3c7",
    "real orbits and the magnetometer (Keplerian with J2, TLE, ephemeris, full IGRF)":
        "eeede5f 4078bc5 1a7cabc ffa343c 6f05850 39c9e26 1f10a60 28cd94c d5dabad d3f3e10 f724390 30a5cea d75526b",
    "honesty where the data cannot decide (statuses, multistart, residual tests, parts, calibration)":
        "b38e068 53e6644 bc6b24c 8b26c03 752be8b ba00703 c81e7e6 7ec1290 855fe82 80f4bae 9f8e930 125b708 eaa7034 "
        "e737478 71bba0e 12def7e f63244f ac1f961 976383d 932da08 ff25834 a84cf5c 8712d34 6ae35d3 67c535f c2662f1 "
        "a555452 3c86eeb f66d066",
    "how long an estimate holds (bands, ggfit horizon, season and successive studies)":
        "516914a 6026e89 5f11e5d 78b34e8 8fe1f08 ec0aaa9 3348d27 93cc976 bc89457 c0b9260 ecf92b6 084ab70",
}


def git(*args: str) -> str:
    return subprocess.run(("git", *args), check=True, capture_output=True, text=True).stdout


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--base", default="033c2f5", help="where the redesign began (default 033c2f5)")
    parser.add_argument("--fixed", default="eab2a45", help="where the tidy ended and the user tests began")
    parser.add_argument("--rev", default="HEAD", help="the tree to count (default HEAD)")
    args = parser.parse_args()
    try:
        before = set(git("rev-list", args.base).split())
        tidied = set(git("rev-list", args.fixed).split())
        owner = {git("rev-parse", short).strip(): name for name, shorts in CAPABILITIES.items()
                 for short in shorts.split()}
        files = [f for f in git("ls-tree", "-r", "--name-only", args.rev).split()
                 if f.endswith(".py") and f.split("/")[0] in ("ggfit", "studies")]
        lines = collections.Counter()
        for path in files:
            for row in git("blame", "-M", "-C", "--porcelain", args.rev, "--", path).splitlines():
                commit = row.split(" ", 1)[0]
                if not row.startswith("\t") and len(commit) == 40 and row.count(" ") in (2, 3):
                    lines[_owner(commit, before, tidied, owner, args)] += 1
        base_total = _total(args.base)
        net = collections.Counter()
        commit = None
        for row in git("log", "--no-merges", "--numstat", "--format=C %H", f"{args.base}..{args.rev}", "--",
                       "ggfit/*.py", "ggfit/**/*.py", "studies/*.py").splitlines():
            if row.startswith("C "):
                commit = row[2:]
            elif row.count("\t") == 2 and row.split("\t")[0].isdigit():
                added, removed, _ = row.split("\t")
                net[_owner(commit, before, tidied, owner, args)] += int(added) - int(removed)
    except subprocess.CalledProcessError as error:
        sys.exit(f"line_count: error: needs a git checkout with its history (git {error.cmd[1]} failed)")
    except FileNotFoundError:
        sys.exit("line_count: error: needs git")
    total = sum(lines.values())
    house = lines["before " + args.base] + lines["the house"]
    width = max(map(len, lines)) + 2
    print(f"{args.rev}: {total} lines in {len(files)} files (ggfit/ and studies/, wc -l); {args.base}: {base_total}")
    print(f"  {'written by':<{width}}{'lines':>6}{'net':>8}  (net: added minus removed by its commits)")
    for name, n in lines.most_common():
        print(f"  {name:<{width}}{n:>6}{net[name] if not name.startswith('before') else '':>8}")
    print(f"the code {args.base} had, as the redesign left it (before + the house): {house}, "
          f"{base_total - house} fewer than {args.base}'s {base_total}")


def _owner(commit: str, before: set, tidied: set, owner: dict, args) -> str:
    if commit in before:
        return "before " + args.base
    if commit not in tidied:
        return "after " + args.fixed
    return owner.get(commit, "the house")


def _total(rev: str) -> int:
    counts = git("grep", "-c", "", rev, "--", "ggfit/*.py", "ggfit/**/*.py", "studies/*.py").splitlines()
    return sum(int(row.rsplit(":", 1)[1]) for row in counts)


if __name__ == "__main__":
    main()

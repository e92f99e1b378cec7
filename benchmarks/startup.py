"""Start-up time of the command line against a bare scientific-Python start.

Run:  python benchmarks/startup.py --out benchmarks/startup.md   (15 runs of each)

Each command runs as a fresh process, interleaved (one of each per round, so a slow spell
of the machine hits all of them alike); the medians and the ratios against the baseline
``python -c "import numpy, scipy.integrate, scipy.optimize"`` of the same run. The goal:
``fluidrod insert paper-curved`` within 2 times the baseline.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import subprocess
import sys
import time
from pathlib import Path

BASELINE = ("baseline", [sys.executable, "-c", "import numpy, scipy.integrate, scipy.optimize"])
COMMANDS = [
    BASELINE,
    ("import fluidrod", [sys.executable, "-c", "import fluidrod"]),
    ("fluidrod --version", [sys.executable, "-m", "fluidrod", "--version"]),
    ("fluidrod insert paper-curved", [sys.executable, "-m", "fluidrod", "insert", "paper-curved"]),
]


def run_once(command: list[str]) -> float:
    t0 = time.perf_counter()
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - t0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=15)
    parser.add_argument("--out", type=Path, help="write the table as Markdown here")
    args = parser.parse_args(argv)
    for _, command in COMMANDS:  # warm the file cache and the bytecode
        run_once(command)
    times: dict[str, list[float]] = {name: [] for name, _ in COMMANDS}
    for _ in range(args.repeat):
        for name, command in COMMANDS:
            times[name].append(run_once(command))
    base = statistics.median(times[BASELINE[0]])
    lines = [
        "# Start-up benchmark",
        "",
        f"`python benchmarks/startup.py` on {platform.platform()}, Python "
        f"{platform.python_version()}, {os.cpu_count()} cores; {args.repeat} interleaved runs "
        "of each command as a fresh process. Goal: `fluidrod insert paper-curved` within "
        "2 times the baseline.",
        "",
        "| command | median (s) | min-max (s) | ratio to baseline |",
        "|---|---|---|---|",
    ]
    for name, _ in COMMANDS:
        t = times[name]
        lines.append(
            f"| {name} | {statistics.median(t):.3f} | {min(t):.3f}-{max(t):.3f} | "
            f"{statistics.median(t) / base:.2f} |"
        )
    text = "\n".join(lines) + "\n"
    print(text)
    if args.out:
        args.out.write_text(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())

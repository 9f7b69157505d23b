"""``make bench``: every benchmark under benches/, each printing ratios against its peer.

Each ``bench_*.py`` module has a ``main() -> str`` returning a Markdown table, which is printed
and saved under ``benches/results/`` with the machine it ran on. Names on the command line
(``benches/run.py bench_controllers``) run only those benchmarks.
"""

from __future__ import annotations

import importlib.util
import os
import platform
import sys
import time
from pathlib import Path

from octopath.atomic import write_atomic

HERE = Path(__file__).parent


def machine() -> str:
    """One line saying where the numbers come from."""
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{cpu}, {os.cpu_count()} logical CPUs, Python {platform.python_version()}"


def main() -> int:
    out_dir = HERE / "results"
    out_dir.mkdir(exist_ok=True)
    wanted = set(sys.argv[1:])
    for path in sorted(HERE.glob("bench_*.py")):
        if wanted and path.stem not in wanted:
            continue
        spec = importlib.util.spec_from_file_location(path.stem, path)
        assert spec and spec.loader
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        print(f"== {path.stem}")
        table = module.main()
        stamp = time.strftime("%Y-%m-%d %H:%M")
        report = f"# {path.stem}\n\n{stamp} on {machine()}\n\n{table}\n"
        print(report)
        write_atomic(out_dir / f"{path.stem}.md", report)
    return 0


if __name__ == "__main__":
    sys.exit(main())

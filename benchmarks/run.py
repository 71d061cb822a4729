"""Run every benchmark and gather their reports into benchmarks/RESULTS.md.

Each ``benchmarks/bench_<topic>.py`` has ``main() -> str`` that measures, returns a
markdown section, and is runnable alone (``python -m benchmarks.bench_<topic>``), writing
``benchmarks/results/<topic>.md`` (or sections of its own names). ``python -m benchmarks.run [TOPIC ...]`` reruns the
named ones (default: all) and rebuilds RESULTS.md from every section on disk.
"""
from __future__ import annotations

import importlib
import os
import platform
import sys
from pathlib import Path

_HERE = Path(__file__).parent
_RESULTS = _HERE / "results"


def _topics() -> list[str]:
    return sorted(p.stem.removeprefix("bench_") for p in _HERE.glob("bench_*.py"))


def write_section(topic: str, text: str) -> None:
    """Store one benchmark's markdown section (called by each bench module's ``__main__``)."""
    _RESULTS.mkdir(exist_ok=True)
    (_RESULTS / f"{topic}.md").write_text(text.rstrip() + "\n")


def _gather() -> None:
    cpu = platform.processor() or platform.machine()
    head = ["# Benchmark results", "",
            f"Machine: {os.cpu_count()} cores ({cpu}), {platform.system()}, Python {platform.python_version()}. "
            "Every section names the command that produced it; `make bench` reruns them all.", ""]
    body = [p.read_text() for p in sorted(_RESULTS.glob("*.md"))]  # a bench may write several (populate-easy, -hard)
    (_HERE / "RESULTS.md").write_text("\n".join(head) + "\n" + "\n".join(body))


def main(argv: list[str]) -> None:
    """Run the named benchmarks (default: all), then rebuild RESULTS.md."""
    for topic in argv or _topics():
        module = importlib.import_module(f"benchmarks.bench_{topic}")
        write_section(topic, module.main())
    _gather()


if __name__ == "__main__":
    main(sys.argv[1:])

"""The command line frame: every verb has --help; usage mistakes are one line, exit 2."""
import subprocess
import sys

import pytest

from scenesit.cli import build_parser

VERBS = ("make-room", "reconstruct", "detect-seats", "build-scene", "play-clip", "render", "populate-room")


def _run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "scenesit.cli", *args], capture_output=True, text=True,
                          timeout=120)


def test_every_verb_is_registered():
    sub = next(a for a in build_parser()._actions if a.dest == "verb")
    assert set(VERBS) <= set(sub.choices)


@pytest.mark.parametrize("verb", VERBS)
def test_help_of_every_verb(verb):
    proc = _run(verb, "--help")
    assert proc.returncode == 0 and f"usage: scenesit {verb}" in proc.stdout


@pytest.mark.parametrize("args, needle", [
    ((), "VERB"),
    (("fly",), "invalid choice"),
    (("render",), "required"),
    (("reconstruct", "scan.ply", "--out", "m.ply", "--units", "furlongs"), "--units"),
])
def test_usage_mistakes_are_one_line(args, needle):
    proc = _run(*args)
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2 and len(lines) == 1 and needle in lines[0], proc.stderr

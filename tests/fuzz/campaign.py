"""A fuzz campaign: the fuzz tests with many examples, their outcomes counted by kind.

    python -m tests.fuzz.campaign 2000        # about 2000 examples per fuzz test

Runs ``tests/fuzz`` in this process with ``PETRIFLOW_FUZZ_EXAMPLES=N`` and
``PETRIFLOW_FUZZ_CAMPAIGN`` set (so a failing outcome is counted, not raised), new random
examples on every run, then prints every outcome with its count and the first input of
each failing one.  Exit status 1 when any outcome failed.
"""

from __future__ import annotations

import os
import sys
import time

import pytest


def main(argv: list[str]) -> int:
    examples = argv[0] if argv else "1000"
    os.environ["PETRIFLOW_FUZZ_EXAMPLES"] = examples
    os.environ["PETRIFLOW_FUZZ_CAMPAIGN"] = "1"
    os.environ.pop("CI", None)
    started = time.monotonic()
    pytest.main(["-q", "-p", "no:cacheprovider", "--no-header", "-x",
                 os.path.join(os.path.dirname(__file__))])
    from tests.fuzz.strategies import FAILURES, OUTCOMES, REASONS, WITNESSES

    total = sum(OUTCOMES.values())
    print(f"\n{total} inputs in {time.monotonic() - started:.0f} s")
    for key, n in sorted(OUTCOMES.items()):
        print(f"{n:8d}  {key}")
    print("\nthe command's refusals, by reason (the 25 most common):")
    for reason, n in REASONS.most_common(25):
        print(f"{n:8d}  {reason}")
    failed = {k: v for k, v in OUTCOMES.items() if k.split(": ", 1)[1].startswith(FAILURES)}
    for key in failed:
        print(f"\nfirst input of {key}:\n  {WITNESSES.get(key)}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))

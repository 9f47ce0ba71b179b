"""Record the golden hashes that discharge streams by identity moved (issue 21, item 2).

Until December 2026 pair ``k = packing * len(openings) + i`` of a batch drew from stream
``k`` of the seed, and a single discharge from ``Rng::new(seed)``; since then every
discharge draws the stream of its identity (seed, packing index, opening:
``rust/streams.rs``). That moves, by design, the discharge cases of
``tests/test_golden.py`` and no other. This script recomputes every case
(``test_golden.current``), refuses to write anything if a case outside ``MOVED`` differs
from ``tests/data/golden_e6c568a.json`` (or a ``MOVED`` case does not), and writes the
``MOVED`` cases, with how they were made, to ``tests/data/golden_streams.json``. The old
values stay checked: ``test_the_by_index_streams_are_those_of_e6c568a``.

Run once, on branch ``streams`` on top of commit d315f72, in the commit that introduced
``rust/streams.rs``:

    python tools/record_golden_streams.py
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

import test_golden  # noqa: E402

MOVED = (
    "discharge/fast",
    "discharge/plain",
    "discharge_repeated/fast",
    "discharge_repeated/plain",
    "discharges/fast",
    "discharges/plain",
    "jamming/fast/discharge_delta",
)
"""The cases whose discharges draw other streams: every discharge, single or batched."""


def main() -> int:
    old = test_golden.read_golden(test_golden.FILES[0])
    new = test_golden.current()
    unexpected = sorted(c for c in old if (new[c] != old[c]) != (c in MOVED))
    if unexpected:
        print(f"refused: these cases moved, or did not move, against expectation: {unexpected}", file=sys.stderr)
        return 1
    base = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True)
    record = {
        "_recorded": {
            "by": "tools/record_golden_streams.py",
            "on": f"branch streams, on top of {base.stdout.strip()}",
            "reason": "discharges draw the stream of their identity (seed, packing index, opening), not of their "
            "place in a list (issue 21, item 2); every other case is e6c568a's, unchanged",
        },
        **{case: new[case] for case in MOVED},
    }
    path = ROOT / "tests" / "data" / "golden_streams.json"
    path.write_text(json.dumps(record, indent=1, sort_keys=True) + "\n")
    print(f"wrote {len(MOVED)} cases to {path.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

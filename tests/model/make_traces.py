"""Record the digests of the runs of ``traces.py`` into ``data/traces/digests.json``.

    .venv/bin/python tests/model/make_traces.py

Run it only when a change of what the runtime computes is intended: the
digests are what ``test_traces.py`` holds the runtime to. The
libraries beside them were taught by ``hitab demo NAME --project P`` and
written by ``hitab export P NAME.json``.
"""

from __future__ import annotations

import json

from traces import DIGESTS, runs


def main() -> None:
    out = {}
    for name, run in runs():
        out[name] = run()
        print(name, out[name], flush=True)
    DIGESTS.write_text(json.dumps(out, indent=1, sort_keys=True) + "\n")


if __name__ == "__main__":
    main()

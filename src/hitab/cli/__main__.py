"""``python -m hitab.cli ARGS``: the same as ``hitab ARGS``."""

from hitab.cli import main

raise SystemExit(main())

"""``python -m hitab ARGS``: the same as ``hitab ARGS``, exit status too."""

from hitab.cli import main

raise SystemExit(main())

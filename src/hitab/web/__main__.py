"""``python -m hitab.web [PROJECT] [--scenario S] …``: the same as ``hitab serve``."""

from hitab.cli.serve import main

raise SystemExit(main())

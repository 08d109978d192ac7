"""``python -m hitab.web [PROJECT] [--scenario S] …``: the same as ``hitab serve``."""

from hitab.web.cli import main

raise SystemExit(main())

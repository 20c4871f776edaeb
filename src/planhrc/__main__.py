"""``python -m planhrc``: the command line (as the ``planhrc`` script)."""

from planhrc.cli.main import main

raise SystemExit(main())

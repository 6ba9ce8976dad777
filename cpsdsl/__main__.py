"""`python -m cpsdsl` is the `cpsdsl` command."""

from .cli import main

raise SystemExit(main())

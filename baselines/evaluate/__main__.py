"""``python -m hunting_env.baselines.evaluate``: the same command as ``hunting-env evaluate``."""

from .cli import main

raise SystemExit(main())

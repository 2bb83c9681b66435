"""Convert an SB3 ``.zip`` model to the code-free ``.npz`` of ``hunting_env.policies.sb3_npz``.

::

    python -m hunting_env.policies.convert runs/x/best.zip out/x.npz --side robot

The ``.zip`` is loaded without unpickling (``hunting_env.policies.safe_load``; ``--trust-pickle``
to run its pickles, for a file you made); the ``.npz`` written acts bit for bit as it does.
"""

from __future__ import annotations

import argparse
import hashlib
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from .sb3_npz import FORMAT, SIDES, export_sb3


def convert(src: str | Path, dst: str | Path, side: str, trust: bool = False,
            source: Mapping[str, Any] | None = None) -> Path:
    """Write the SB3 ``.zip`` ``src`` (loaded without unpickling unless ``trust``) as ``dst``
    (``.npz``); ``source`` defaults to the ``.zip``'s name and SHA-256."""
    from .safe_load import load_sb3  # torch and SB3 only when converting

    model = load_sb3(src, trust=trust)
    digest = hashlib.sha256(Path(src).read_bytes()).hexdigest()
    record = dict(source) if source is not None else {"converted_from": Path(src).name,
                                                      "sha256": digest}
    return export_sb3(model, dst, side, record)


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m hunting_env.policies.convert IN.zip OUT.npz --side robot``: convert."""
    parser = argparse.ArgumentParser(prog="python -m hunting_env.policies.convert",
                                     description="Convert an SB3 .zip model to the code-free "
                                     f"{FORMAT} .npz (loaded without unpickling)")
    parser.add_argument("src", help="the SB3 .zip model")
    parser.add_argument("dst", help="the .npz to write")
    parser.add_argument("--side", choices=SIDES, required=True,
                        help="whose observations the policy reads")
    parser.add_argument("--trust-pickle", action="store_true",
                        help="load the .zip with its pickles (code in it runs: trusted only)")
    args = parser.parse_args(argv)
    out = convert(args.src, args.dst, args.side, trust=args.trust_pickle)
    print(f"wrote {out} ({out.stat().st_size} bytes)")
    return 0


__all__ = ["convert", "main"]

if __name__ == "__main__":
    raise SystemExit(main())

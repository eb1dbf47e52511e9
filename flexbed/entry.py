"""The ``flexbed`` console script: signal handlers first, then the command line.

Installed before numpy, MuJoCo or Rerun are imported, so that SIGINT/SIGTERM/SIGHUP in the
first moments of start-up end the process the same way as later (see docs/errors.md).
"""

from __future__ import annotations

from . import signals

signals.install()  # this module is only the console script's: handlers before anything else

import sys  # noqa: E402

__all__ = ["main"]


def main() -> int:
    try:
        from .cli import main as cli_main

        return cli_main()
    except KeyboardInterrupt as exc:  # during the import of the command line itself
        code = 128 + getattr(exc, "signum", 2)
        print(f"flexbed: {exc if str(exc) else 'interrupted'}; nothing was written yet",
              file=sys.stderr)  # fmt: skip
        return code


if __name__ == "__main__":
    sys.exit(main())

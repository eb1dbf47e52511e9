"""The ``flexbed`` console script: signal handlers first, then the command line.

Installed before numpy, MuJoCo or Rerun are imported, so that SIGINT/SIGTERM/SIGHUP in the
first moments of start-up end the process the same way as later (see docs/errors.md).
"""

from __future__ import annotations

from flexbed import signals

signals.install()  # this module is only the console script's: handlers before anything else
_release = signals.hold()  # a signal before main() runs is raised inside it

import sys  # noqa: E402

__all__ = ["main"]


def main() -> int:
    try:
        _release()
        from flexbed.cli import main as cli_main

        return cli_main()
    except BaseException as exc:  # a signal during the import of the command line itself
        interrupt = signals.interrupt_in(exc)
        if interrupt is None:
            raise
        what = interrupt if isinstance(interrupt, signals.Interrupted) else "interrupted"
        print(f"flexbed: {what}; nothing was written yet", file=sys.stderr)
        return 128 + getattr(interrupt, "signum", 2)


if __name__ == "__main__":
    sys.exit(main())

"""``python -m mpcshare``: the same as the ``mpcshare`` console script."""

try:  # a Ctrl-C while the command line is imported is an interruption too, not a traceback
    from mpcshare.cli import main
except KeyboardInterrupt:
    import sys

    print("error: interrupted", file=sys.stderr)
    raise SystemExit(130) from None

raise SystemExit(main())

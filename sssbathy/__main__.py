"""``python -m sssbathy``: the same as the ``sssbathy`` command."""

from sssbathy.cli.entry import main

if __name__ == "__main__":
    main()

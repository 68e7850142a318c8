"""``python -m regensus``: the ``regensus`` command."""

from regensus.cli.app import main

main()

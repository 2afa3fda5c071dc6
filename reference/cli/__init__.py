"""The `ploc` command line: one entry point with subcommands (see main.py)."""

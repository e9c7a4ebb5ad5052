"""Subcommands of the ``hexapod`` CLI, one module each (see hexapod.cli)."""

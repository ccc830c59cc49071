"""Subcommands of the ``pbd`` tool provided by pbd_sim (entry-point group ``pbd.commands``)."""

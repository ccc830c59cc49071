"""Subcommands of the ``pbd`` tool that belong to the learner package."""

"""The graph commands of the ``pbd`` tool (entry-point group ``pbd.commands``)."""

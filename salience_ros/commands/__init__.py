"""Implementations of the ``salience-ros`` subcommands."""

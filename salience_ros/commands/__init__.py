"""
The ``salience-ros`` subcommands, one module each.

They are registered in :data:`salience_ros.cli.COMMANDS`.

A command module has ``HELP`` (one line for ``salience-ros --help``), ``DESCRIPTION``,
``add_arguments(parser)`` and ``main(args) -> int`` (the exit code; ``args.ros_args`` holds what
followed a ``--ros-args``). A ValueError or OSError it raises becomes one error line and exit 2.
``options`` holds what several commands share, ``graph_client`` the short-lived client node of
``topic``, ``param`` and ``mask``.

May import ``core``, ``io``, ``reporting``, ``runner``, ``nodes`` and (``make-demo-bag`` only)
``demo``.
"""

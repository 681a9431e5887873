"""Sub-commands of ``cvt-fmu``: one module each, with ``register(subparsers)``.

Command modules import the physics lazily (inside their ``run``), and they are the
only place in ``cvt_fmu`` where plotting, progress bars and Rerun are used.
``safeguards`` is not a command: it holds what ``cvt-fmu`` and ``powertrain-demo``
share (output paths checked before the work, outputs renamed into place all or none,
SIGINT and SIGTERM).
"""

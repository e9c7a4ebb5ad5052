"""hexapod: host tooling and float reference model for the PhantomX AX-12 hexapod.

Modules: :mod:`hexapod.robot` (the robot description), and the command-line
tool ``hexapod`` (:mod:`hexapod.cli`) whose subcommands live in
:mod:`hexapod.commands`.
"""

__version__ = "0.1.0"

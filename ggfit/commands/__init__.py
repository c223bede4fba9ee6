"""The commands of ``ggfit``: one module per command, each with ``add_<name>(subparsers)``.

``add_<name>`` declares the command's arguments (through ``_arguments.command``, which takes the
name and help texts from ``_run_<name>`` and its docstring) and sets ``run=_run_<name>``;
``_run_<name>(args) -> int`` calls ``ggfit.pipeline`` (or the library) and prints or writes.
``_arguments`` holds the argument types, the options several commands share and the output checks.
``ggfit.cli`` registers the commands and owns the parser, ``main`` and the error lines.
"""

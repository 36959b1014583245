"""The subcommands of the ``cspr`` command, one module each.

A command module has ``register(subparsers)``, which adds its parser and
sets ``run=function(args, stdout, stderr) -> exit code`` as its default.
:data:`cspr.cli.COMMANDS` lists the modules, in the order of ``cspr --help``.
"""

"""One module per `pepper-imitate` subcommand.

Each module defines ``add_parser(subparsers)`` which registers its subcommand and sets
``func`` (a callable taking the parsed namespace and returning an exit code). Modules import
their heavy dependencies inside ``func`` so that ``pepper-imitate --help`` stays fast.
"""

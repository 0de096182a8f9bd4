"""One module per gcnsim subcommand: `add_arguments(parser)` and `run(args) -> int`. Kept thin: they parse,
call the library, print. Library code never imports from here."""

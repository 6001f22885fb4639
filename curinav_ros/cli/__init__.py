"""The `curinav` command line: one subcommand module per area."""

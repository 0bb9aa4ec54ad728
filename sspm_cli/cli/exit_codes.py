"""The exit statuses of ``sspm`` (docs/commands/configs.md, "Exit codes"), below every CLI module so that each can read them."""

EXIT_BAD_INPUT = 2
EXIT_SPECS_FAILED = 3   # ran, but the design fails its step (e) specifications
EXIT_WRITE_FAILED = 4   # the results could not be written (disk full, permissions); nothing was changed
#: An interrupted run (as shells report SIGINT).
EXIT_INTERRUPTED = 130

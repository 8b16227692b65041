"""The `magsat` command. Each subcommand lives in `cmd_<name>.py` with `register(subparsers)`."""
